//! The expansion of `fuzzy!`, kept here so it is unit-tested without a compiler in the loop;
//! `fuzzy-macros` only converts between `proc_macro` and `proc_macro2` token streams.
//!
//! The input is options, `name = value` separated by commas, then inline FCL unless a file is
//! named:
//! * `fuzzy!(file = "rules/x.fcl", resolution = 64, fixed = "I16F16", block = "x")`: the path
//!   is relative to `CARGO_MANIFEST_DIR` (or absolute). Errors carry `path:line:col` and the
//!   source line; the expansion always starts with an `include_str!` of the file so that
//!   editing it rebuilds the crate, also while it has errors.
//! * `fuzzy! { FUNCTION_BLOCK tiny … END_FUNCTION_BLOCK }` (options may come first, each
//!   followed by a comma): inline FCL as Rust tokens. Errors point at the offending token.
//!   Limits: the text must be valid Rust tokens (balanced brackets, no stray `'` or `"`,
//!   `(* … *)` comments must hold valid tokens), `//` and `/* */` comments are dropped by
//!   Rust's lexer, and the line-based fuzzylite dialect cannot be written this way (token
//!   layout is not kept).
//!
//! `runtime = path` names the runtime in the generated code; the last one given wins, and
//! without one it is [`DEFAULT_RUNTIME`]. The `fuzzy` facade's `fuzzy!` is a `macro_rules!`
//! that passes `runtime = $crate::runtime` before the user's arguments, so the choice depends
//! only on which macro is called, never on the user's `Cargo.toml`.

use super::fixed::{FixedType, GenOptions, codes};
use super::rust;
use crate::diag::{self, Diagnostic, RenderOptions, SourceFile};
use proc_macro2::{Delimiter, Spacing, Span, TokenStream, TokenTree};
use quote::{quote, quote_spanned};
use std::ops::Range;
use std::path::{Path, PathBuf};

/// Where the macro runs.
#[derive(Debug, Clone, Default)]
pub struct MacroEnv {
    /// `CARGO_MANIFEST_DIR` of the crate being compiled: where a relative `file` starts.
    pub manifest_dir: PathBuf,
}

fn error_at(span: Span, message: &str) -> TokenStream {
    quote_spanned!(span=> ::core::compile_error!(#message);)
}

/// FCL text made of tokens, with the byte range of every token in it.
#[derive(Debug, Default)]
pub struct TokenText {
    /// The text.
    pub text: String,
    /// Byte range and span of each token (groups contribute their delimiters).
    pub map: Vec<(Range<usize>, Span)>,
}

impl TokenText {
    /// The span of the token at or after byte `offset` (the last token past the end).
    pub fn span_at(&self, offset: usize) -> Span {
        self.map
            .iter()
            .find(|(r, _)| r.end > offset)
            .or(self.map.last())
            .map_or_else(Span::call_site, |(_, s)| *s)
    }
}

/// Writes tokens as FCL text: tokens separated by spaces, except after a joint punctuation
/// (`:=`, `..`) and between a sign and a number; a newline after each `;`.
pub fn tokens_to_text(tokens: TokenStream) -> TokenText {
    let mut out = TokenText::default();
    write_tokens(tokens, &mut out);
    out
}

fn write_tokens(tokens: TokenStream, out: &mut TokenText) {
    let mut glue = false;
    let mut iter = tokens.into_iter().peekable();
    while let Some(tt) = iter.next() {
        if !glue && !out.text.is_empty() && !out.text.ends_with('\n') {
            out.text.push(' ');
        }
        glue = false;
        match tt {
            TokenTree::Group(g) => {
                let (open, close) = match g.delimiter() {
                    Delimiter::Parenthesis => ("(", ")"),
                    Delimiter::Bracket => ("[", "]"),
                    Delimiter::Brace => ("{", "}"),
                    Delimiter::None => ("", ""),
                };
                let start = out.text.len();
                out.text.push_str(open);
                out.map.push((start..out.text.len(), g.span_open()));
                write_tokens(g.stream(), out);
                let start = out.text.len();
                out.text.push_str(close);
                out.map.push((start..out.text.len(), g.span_close()));
            }
            TokenTree::Punct(p) => {
                let start = out.text.len();
                out.text.push(p.as_char());
                out.map.push((start..out.text.len(), p.span()));
                let next_is_number = matches!(
                    iter.peek(),
                    Some(TokenTree::Literal(l)) if l.to_string().starts_with(|c: char| c.is_ascii_digit())
                );
                glue = p.spacing() == Spacing::Joint
                    || (matches!(p.as_char(), '-' | '+') && next_is_number);
                if p.as_char() == ';' {
                    out.text.push('\n');
                }
            }
            TokenTree::Ident(i) => {
                let start = out.text.len();
                out.text.push_str(&i.to_string());
                out.map.push((start..out.text.len(), i.span()));
            }
            TokenTree::Literal(l) => {
                let start = out.text.len();
                out.text.push_str(&l.to_string());
                out.map.push((start..out.text.len(), l.span()));
            }
        }
    }
}

/// The runtime path generated code uses when the macro is given none: the `fuzzy-runtime`
/// crate, the dependency of a crate that uses `fuzzy-macros` directly. The `fuzzy` facade's
/// `fuzzy!` passes `runtime = $crate::runtime` first.
pub const DEFAULT_RUNTIME: &str = "::fuzzy_runtime";

/// The option names, in the order the messages list them.
const OPTION_NAMES: &str = "`file`, `resolution`, `fixed`, `block` or `runtime`";

/// What `fuzzy!` was given: the options, then inline FCL unless a `file` is named.
#[derive(Debug)]
pub struct MacroArgs {
    /// The `file` argument and its span.
    pub file: Option<(String, Span)>,
    /// `resolution`, `fixed` and `block` (its `runtime_path` is unused: see `runtime`).
    pub options: GenOptions,
    /// The path generated code names the runtime by, as tokens (a `$crate` from the facade's
    /// `macro_rules!` resolves only as a token); the last `runtime` given, else
    /// [`DEFAULT_RUNTIME`].
    pub runtime: TokenStream,
    /// The tokens after the options: inline FCL (empty with `file`).
    pub fcl: TokenStream,
}

fn unquote(lit: &proc_macro2::Literal) -> Option<String> {
    syn::parse2::<syn::LitStr>(TokenTree::Literal(lit.clone()).into())
        .ok()
        .map(|s| s.value())
}

/// True when `tokens[at..]` starts like an option: a name and `=` (FCL never does).
fn starts_an_option(tokens: &[TokenTree], at: usize) -> bool {
    matches!(
        (tokens.get(at), tokens.get(at + 1)),
        (Some(TokenTree::Ident(_)), Some(TokenTree::Punct(p))) if p.as_char() == '='
    )
}

/// Parses `name = value, …` options, then takes the rest as inline FCL. `runtime` takes a path
/// (every token up to the next `,`); the other options take one literal.
pub fn parse_args(input: TokenStream) -> Result<MacroArgs, TokenStream> {
    let tokens: Vec<TokenTree> = input.into_iter().collect();
    let mut args = MacroArgs {
        file: None,
        options: GenOptions::default(),
        runtime: DEFAULT_RUNTIME
            .parse()
            .map_err(|_| error_at(Span::call_site(), "fuzzy!: bad default runtime path"))?,
        fcl: TokenStream::new(),
    };
    let mut at = 0;
    while starts_an_option(&tokens, at) {
        let TokenTree::Ident(key) = &tokens[at] else {
            break;
        };
        let name = key.to_string();
        at += 2;
        if name == "runtime" {
            let end = tokens[at..]
                .iter()
                .position(|t| matches!(t, TokenTree::Punct(p) if p.as_char() == ','))
                .map_or(tokens.len(), |n| at + n);
            let path: TokenStream = tokens[at..end].iter().cloned().collect();
            let span = tokens.get(at).map_or(key.span(), TokenTree::span);
            args.runtime = rust::check_runtime_path(path)
                .map_err(|m| error_at(span, &format!("fuzzy!: `runtime`: {m}")))?;
            at = end;
        } else {
            let value = match tokens.get(at) {
                Some(TokenTree::Literal(l)) => l,
                Some(other) => {
                    return Err(error_at(other.span(), "fuzzy!: expected a literal value"));
                }
                None => return Err(error_at(key.span(), "fuzzy!: missing value")),
            };
            set_option(&mut args, key, value)?;
            at += 1;
        }
        match tokens.get(at) {
            None => break,
            Some(TokenTree::Punct(p)) if p.as_char() == ',' => at += 1,
            Some(other) => {
                return Err(error_at(
                    other.span(),
                    "fuzzy!: expected `,` between options",
                ));
            }
        }
    }
    args.fcl = tokens[at..].iter().cloned().collect();
    match (&args.file, tokens.get(at)) {
        (Some(_), Some(extra)) => Err(error_at(
            extra.span(),
            "fuzzy!: inline FCL after `file = \"…\"`: give one or the other",
        )),
        (None, None) => Err(error_at(
            Span::call_site(),
            "fuzzy!: expected `file = \"…\"` or inline FCL (`FUNCTION_BLOCK … END_FUNCTION_BLOCK`)",
        )),
        _ => Ok(args),
    }
}

/// Sets the literal-valued option `key`; errors point at the value (or at an unknown name).
fn set_option(
    args: &mut MacroArgs,
    key: &proc_macro2::Ident,
    value: &proc_macro2::Literal,
) -> Result<(), TokenStream> {
    let span = value.span();
    match key.to_string().as_str() {
        "file" => match unquote(value) {
            Some(s) => args.file = Some((s, span)),
            None => return Err(error_at(span, "fuzzy!: `file` takes a string")),
        },
        "fixed" => {
            let name = unquote(value).ok_or_else(|| {
                error_at(span, "fuzzy!: `fixed` takes a string such as \"I16F16\"")
            })?;
            args.options.fixed =
                FixedType::parse(&name).map_err(|m| error_at(span, &format!("fuzzy!: {m}")))?;
        }
        "block" => {
            args.options.block = Some(
                unquote(value).ok_or_else(|| error_at(span, "fuzzy!: `block` takes a string"))?,
            );
        }
        "resolution" => {
            let n = syn::parse2::<syn::LitInt>(TokenTree::Literal(value.clone()).into())
                .ok()
                .and_then(|l| l.base10_parse::<u32>().ok())
                .ok_or_else(|| error_at(span, "fuzzy!: `resolution` takes a positive integer"))?;
            // Checked here, so the error points at the argument rather than the block.
            let n = super::fixed::check_resolution(n)
                .map_err(|m| error_at(span, &format!("fuzzy!: `resolution`: {m}")))?;
            args.options.resolution = Some(n);
        }
        other => {
            return Err(error_at(
                key.span(),
                &format!("fuzzy!: unknown option `{other}`; expected {OPTION_NAMES}"),
            ));
        }
    }
    Ok(())
}

/// Expands `fuzzy!(…)`.
pub fn expand(input: TokenStream, env: &MacroEnv) -> TokenStream {
    let args = match parse_args(input) {
        Ok(a) => a,
        Err(e) => return e,
    };
    match args.file.clone() {
        Some(file) => expand_file(file, &args, env),
        None => expand_tokens(&args),
    }
}

fn expand_file((path, span): (String, Span), args: &MacroArgs, env: &MacroEnv) -> TokenStream {
    let full = if Path::new(&path).is_absolute() {
        PathBuf::from(&path)
    } else {
        env.manifest_dir.join(&path)
    };
    let bytes = match std::fs::read(&full) {
        Ok(b) => b,
        Err(e) => {
            return error_at(
                span,
                &format!(
                    "fuzzy!: cannot read `{path}`: {e} (a relative path starts at the crate's \
                     CARGO_MANIFEST_DIR)"
                ),
            );
        }
    };
    let full_str = full.display().to_string();
    let track = quote_spanned!(span=> const _: &str = ::core::include_str!(#full_str););
    let decoded = diag::decode(path.clone(), &bytes);
    if let Some(error) = decoded.error {
        let text = render(&decoded.source, &[error]);
        let e = error_at(span, &text);
        return quote!(#track #e);
    }
    match rust::compile_with_runtime(&decoded.source, &args.options, &args.runtime) {
        Ok(out) => {
            let items = out.tokens();
            quote!(#track #items)
        }
        Err(diags) => {
            let errors: Vec<Diagnostic> = diags.into_iter().filter(Diagnostic::is_error).collect();
            let text = render(&decoded.source, &errors);
            let e = error_at(span, &format!("fuzzy!: `{path}` does not compile:\n{text}"));
            quote!(#track #e)
        }
    }
}

fn render(source: &SourceFile, diags: &[Diagnostic]) -> String {
    diag::render_text(source, diags, &RenderOptions::default())
}

fn expand_tokens(args: &MacroArgs) -> TokenStream {
    let text = tokens_to_text(args.fcl.clone());
    let source = SourceFile::new("<fuzzy! tokens>", text.text.clone());
    match rust::compile_with_runtime(&source, &args.options, &args.runtime) {
        Ok(out) => out.tokens(),
        Err(diags) => diags
            .iter()
            .filter(|d| d.is_error())
            .map(|d| {
                let span = if d.code == codes::BAD_OPTION && d.span() == Default::default() {
                    Span::call_site()
                } else {
                    text.span_at(d.span().start as usize)
                };
                let mut msg = format!("{} [{}]", d.message, d.code);
                if let Some(label) = d.labels.first().filter(|l| !l.message.is_empty()) {
                    msg.push_str(&format!(": {}", label.message));
                }
                if let Some(help) = &d.help {
                    msg.push_str(&format!("\nhelp: {help}"));
                }
                error_at(span, &msg)
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TINY: &str = r#"
        FUNCTION_BLOCK tiny
        VAR_INPUT x : REAL; RANGE := (-1 .. 1); END_VAR
        VAR_OUTPUT y : REAL; RANGE := (0 .. 1); END_VAR
        FUZZIFY x TERM lo := (-1, 1) (1, 0); TERM hi := (-1, 0) (1, 1); END_FUZZIFY
        DEFUZZIFY y TERM a := 0; TERM b := 1; METHOD : COGS; DEFAULT := 0; END_DEFUZZIFY
        RULEBLOCK r AND : MIN; ACCU : MAX;
            RULE 1 : IF x IS lo THEN y IS a;
            RULE 2 : IF x IS hi THEN y IS b;
        END_RULEBLOCK
        END_FUNCTION_BLOCK
    "#;

    #[test]
    fn token_text_glues_signs_and_joint_punctuation() {
        let ts: TokenStream = "RANGE := (-1 .. 1.5); x IS y;".parse().unwrap();
        let t = tokens_to_text(ts);
        assert_eq!(t.text, "RANGE := ( -1 .. 1.5) ;\nx IS y ;\n");
    }

    #[test]
    fn inline_tokens_expand_to_a_controller() {
        let ts: TokenStream = TINY.parse().unwrap();
        let out = expand(ts, &MacroEnv::default()).to_string();
        assert!(out.contains("pub struct Tiny"), "{out}");
        assert!(out.contains("pub struct TinyInputs"), "{out}");
        assert!(!out.contains("compile_error"), "{out}");
    }

    #[test]
    fn inline_syntax_error_points_at_the_token() {
        let ts: TokenStream = TINY.replace("x IS hi", "x IZ hi").parse().unwrap();
        let out = expand(ts, &MacroEnv::default()).to_string();
        assert!(out.contains("compile_error"), "{out}");
    }

    /// The expansion embeds the file with `include_str!` whether it compiles, has an FCL error
    /// or is not valid UTF-8, so that editing it always rebuilds the crate.
    #[test]
    fn file_form_tracks_the_file_also_on_errors() {
        let dir = tempfile::tempdir().unwrap();
        let env = MacroEnv {
            manifest_dir: dir.path().to_owned(),
        };
        let broken = TINY.replace("x IS hi", "x IZ hi");
        for (name, bytes, ok) in [
            ("good.fcl", TINY.as_bytes(), true),
            ("broken.fcl", broken.as_bytes(), false),
            ("binary.fcl", &[0xff, 0xfe, 0x00][..], false),
        ] {
            std::fs::write(dir.path().join(name), bytes).unwrap();
            let input: TokenStream = format!("file = \"{name}\"").parse().unwrap();
            let out = expand(input, &env).to_string();
            let path = dir.path().join(name).display().to_string();
            assert!(out.contains("include_str"), "{name}: {out}");
            assert!(out.contains(&format!("{path:?}")), "{name}: {out}");
            assert_eq!(out.contains("compile_error"), !ok, "{name}: {out}");
        }
    }

    #[test]
    fn bad_options() {
        for (src, needle) in [
            (r#"file = "x.fcl", speed = 3"#, "unknown option `speed`"),
            (
                r#"file = "x.fcl", fixed = "F3""#,
                "not a supported fixed type",
            ),
            (r#"file = "x.fcl", resolution = "a""#, "positive integer"),
            (
                r#"file = "x.fcl", resolution = 0"#,
                "`resolution`: the resolution must be a whole number from 2 to 10000000, found 0",
            ),
            (
                r#"file = "x.fcl", resolution = 5000"#,
                "the generated code samples at most 4096 points",
            ),
            (r#"file = "does/not/exist.fcl""#, "cannot read"),
            (r#"fixed = "I16F16""#, "or inline FCL (`FUNCTION_BLOCK"),
            (
                r#"file = "x.fcl" resolution = 3"#,
                "expected `,` between options",
            ),
            (
                r#"file = "x.fcl", runtime = "x""#,
                "`runtime`: the runtime must be named by a Rust path",
            ),
            (
                r#"runtime = , file = "x.fcl""#,
                "`runtime`: the runtime must be named",
            ),
            (r#"runtime = ::a::b"#, "or inline FCL (`FUNCTION_BLOCK"),
            (
                r#"file = "x.fcl", FUNCTION_BLOCK t"#,
                "inline FCL after `file",
            ),
        ] {
            let out = expand(src.parse().unwrap(), &MacroEnv::default()).to_string();
            assert!(out.contains(needle), "{src}: {out}");
        }
    }

    fn runtime_of(out: &str) -> &'static str {
        match (
            out.contains(":: fuzzy_runtime :: step"),
            out.contains(":: fuzzy :: runtime :: step"),
        ) {
            (true, false) => "::fuzzy_runtime",
            (false, true) => "::fuzzy::runtime",
            _ => "mixed or none",
        }
    }

    /// `fuzzy-macros` used directly names `::fuzzy_runtime`; a `runtime` argument overrides it,
    /// and the last one wins (the facade's comes first, the user's after it).
    #[test]
    fn runtime_argument_chooses_the_path() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("tiny.fcl"), TINY).unwrap();
        let env = MacroEnv {
            manifest_dir: dir.path().to_owned(),
        };
        let facade = "runtime = ::fuzzy::runtime,";
        for (args, want) in [
            (String::new(), "::fuzzy_runtime"),
            (facade.to_owned(), "::fuzzy::runtime"),
            (
                format!("{facade} runtime = ::fuzzy_runtime,"),
                "::fuzzy_runtime",
            ),
            (
                format!("runtime = ::fuzzy_runtime, {facade}"),
                "::fuzzy::runtime",
            ),
        ] {
            let inline = format!("{args} {TINY}");
            let file = format!(r#"{args} file = "tiny.fcl""#);
            let file_then_runtime = format!(r#"file = "tiny.fcl", {args}"#);
            for input in [inline, file, file_then_runtime] {
                let out = expand(input.parse().unwrap(), &env).to_string();
                assert!(!out.contains("compile_error"), "{input}: {out}");
                assert_eq!(runtime_of(&out), want, "{input}");
            }
        }
    }

    /// The crate's `Cargo.toml` plays no part: a manifest naming `fuzzy-runtime` (in a comment
    /// or a dependency), naming only `fuzzy`, or missing gives the same expansion.
    #[test]
    fn the_manifest_is_not_read() {
        let mut outs = Vec::new();
        for manifest in [
            Some("[dependencies]\nfuzzy = { path = \"..\" } # re-exports fuzzy-runtime\n"),
            Some("[dependencies]\nfuzzy-runtime = \"0.1\"\n"),
            Some("[dependencies]\nfuzzy = \"0.1\"\n"),
            None,
        ] {
            let dir = tempfile::tempdir().unwrap();
            std::fs::write(dir.path().join("tiny.fcl"), TINY).unwrap();
            if let Some(text) = manifest {
                std::fs::write(dir.path().join("Cargo.toml"), text).unwrap();
            }
            let env = MacroEnv {
                manifest_dir: dir.path().to_owned(),
            };
            let out = expand(r#"file = "tiny.fcl""#.parse().unwrap(), &env).to_string();
            let path = dir.path().join("tiny.fcl").display().to_string();
            outs.push(out.replace(&format!("{path:?}"), "PATH"));
        }
        assert_eq!(runtime_of(&outs[0]), "::fuzzy_runtime");
        assert!(outs.iter().all(|o| *o == outs[0]));
    }

    /// Options before inline FCL apply to it as they do to a file.
    #[test]
    fn options_apply_to_inline_fcl() {
        let input = format!(r#"fixed = "I8F8", resolution = 16, {TINY}"#);
        let out = expand(input.parse().unwrap(), &MacroEnv::default()).to_string();
        assert!(!out.contains("compile_error"), "{out}");
        assert!(out.contains("types :: I8F8"), "{out}");
        assert!(!out.contains("I16F16"), "{out}");
    }
}
