//! The code generator: checked IR → fixed-point `no_std` Rust (what `fuzzy!` expands to and
//! `fuzzyc gen` writes).
//!
//! For each `FUNCTION_BLOCK drive_ctl` it emits `DriveCtl`, `DriveCtlInputs` and
//! `DriveCtlOutputs`; `DriveCtl::step` converts the fields to raw bits and calls the runtime's
//! `step` ([`fuzzy_runtime::step`]) on a `static` [`fuzzy_runtime::Model`] printed from the
//! [`Tables`] that [`super::fixed::build`] computed. No arithmetic is generated here: it all
//! lives in the runtime, shared with [`super::fixed::FixedEngine`]. Generated code names the
//! runtime by a path the caller chooses (`::fuzzy_runtime`, `::fuzzy::runtime`, or the facade's
//! `$crate::runtime`), so it builds with whichever of the two crates the user depends on.

use super::fixed::{self, GenOptions, Tables, codes};
use crate::diag::{Diagnostic, SourceFile};
use crate::front::{self, FrontOptions};
use crate::ir::{FunctionBlock, Module, SpanTable};
use proc_macro2::{Ident, Literal, Span as PmSpan, TokenStream};
use quote::{format_ident, quote};

/// One generated controller.
#[derive(Debug, Clone)]
pub struct Generated {
    /// The `FUNCTION_BLOCK` name.
    pub block: String,
    /// The controller's type name (`DriveCtl`).
    pub type_name: String,
    /// The tables it embeds.
    pub tables: Tables,
    /// The items.
    pub tokens: TokenStream,
}

/// The output of [`generate`]: every selected block, plus the front end's warnings.
#[derive(Debug, Clone)]
pub struct GenOutput {
    /// The controllers, in source order.
    pub controllers: Vec<Generated>,
    /// Warnings from the front end.
    pub warnings: Vec<Diagnostic>,
}

impl GenOutput {
    /// All items as one token stream.
    pub fn tokens(&self) -> TokenStream {
        self.controllers.iter().map(|g| g.tokens.clone()).collect()
    }
}

/// The runtime path of [`GenOptions::runtime_path`] as tokens, or why it is not a Rust path
/// (`::fuzzy_runtime` for the runtime crate, `::fuzzy::runtime` for the `fuzzy` facade).
pub fn parse_runtime_path(text: &str) -> Result<TokenStream, String> {
    let tokens: TokenStream = text.parse().map_err(|_| runtime_path_error(text.trim()))?;
    check_runtime_path(tokens).map_err(|_| runtime_path_error(text.trim()))
}

/// `tokens` when they form a Rust path (`$crate::runtime` included), else why not.
pub fn check_runtime_path(tokens: TokenStream) -> Result<TokenStream, String> {
    match syn::parse2::<syn::Path>(tokens.clone()) {
        Ok(_) => Ok(tokens),
        Err(_) => Err(runtime_path_error(&tokens.to_string())),
    }
}

fn runtime_path_error(found: &str) -> String {
    format!(
        "the runtime must be named by a Rust path such as `::fuzzy_runtime` or \
         `::fuzzy::runtime`, found `{found}`"
    )
}

/// Compiles FCL text into controllers (front end, table builder, emitter) that name the runtime
/// by `options.runtime_path`.
pub fn compile(source: &SourceFile, options: &GenOptions) -> Result<GenOutput, Vec<Diagnostic>> {
    let runtime = runtime_tokens(options)?;
    compile_with_runtime(source, options, &runtime)
}

/// [`compile`] with the runtime path given as tokens, in place of `options.runtime_path`: the
/// `fuzzy` facade passes `$crate::runtime`, which keeps its meaning only as a token.
pub fn compile_with_runtime(
    source: &SourceFile,
    options: &GenOptions,
    runtime: &TokenStream,
) -> Result<GenOutput, Vec<Diagnostic>> {
    let checked = front::compile(source, &FrontOptions::default())?;
    let controllers = generate_with_runtime(&checked.module, options, runtime)?;
    Ok(GenOutput {
        controllers,
        warnings: checked.warnings,
    })
}

fn runtime_tokens(options: &GenOptions) -> Result<TokenStream, Vec<Diagnostic>> {
    parse_runtime_path(&options.runtime_path).map_err(|message| {
        vec![Diagnostic::error(
            codes::BAD_OPTION,
            message,
            Default::default(),
        )]
    })
}

/// Generates the controllers of a checked module (all blocks, or `options.block`) that name
/// the runtime by `options.runtime_path`.
pub fn generate(module: &Module, options: &GenOptions) -> Result<Vec<Generated>, Vec<Diagnostic>> {
    let runtime = runtime_tokens(options)?;
    generate_with_runtime(module, options, &runtime)
}

/// [`generate`] with the runtime path given as tokens (see [`compile_with_runtime`]).
pub fn generate_with_runtime(
    module: &Module,
    options: &GenOptions,
    runtime: &TokenStream,
) -> Result<Vec<Generated>, Vec<Diagnostic>> {
    let selected: Vec<usize> = match &options.block {
        Some(name) => match module.block(name) {
            Some((i, _)) => vec![i],
            None => {
                let names: Vec<&str> = module.blocks.iter().map(|b| b.name.as_str()).collect();
                return Err(vec![
                    Diagnostic::error(
                        codes::BAD_OPTION,
                        format!("no FUNCTION_BLOCK named `{name}` in this file"),
                        Default::default(),
                    )
                    .with_help(format!("the file defines: {}", names.join(", "))),
                ]);
            }
        },
        None => (0..module.blocks.len()).collect(),
    };
    let options = &GenOptions {
        semantics: options.semantics.or(Some(module.dialect.into())),
        ..options.clone()
    };
    let mut out = Vec::new();
    let mut diags = Vec::new();
    for i in selected {
        let block = &module.blocks[i];
        match generate_block(block, module.spans.get(i), options, runtime) {
            Ok(g) => out.push(g),
            Err(d) => diags.extend(d),
        }
    }
    if diags.is_empty() {
        Ok(out)
    } else {
        Err(diags)
    }
}

/// Formats generated items as a source file (prettyplease), with a header comment.
pub fn to_source(tokens: TokenStream, header: &str) -> String {
    let body = match syn::parse2::<syn::File>(tokens.clone()) {
        Ok(file) => prettyplease::unparse(&file),
        Err(_) => tokens.to_string(),
    };
    let mut text = String::new();
    for line in header.lines() {
        text.push_str("// ");
        text.push_str(line);
        text.push('\n');
    }
    text.push_str(&body);
    text
}

/// Rust keywords that a raw identifier can escape.
const KEYWORDS: &[&str] = &[
    "as", "break", "const", "continue", "else", "enum", "extern", "false", "fn", "for", "if",
    "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref", "return", "static",
    "struct", "trait", "true", "type", "unsafe", "use", "where", "while", "async", "await", "dyn",
    "abstract", "become", "box", "do", "final", "macro", "override", "priv", "typeof", "unsized",
    "virtual", "yield", "try", "gen",
];

fn words(name: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut cur = String::new();
    let chars: Vec<char> = name.chars().collect();
    for (i, &c) in chars.iter().enumerate() {
        if !c.is_ascii_alphanumeric() {
            if !cur.is_empty() {
                words.push(std::mem::take(&mut cur));
            }
            continue;
        }
        let boundary = c.is_ascii_uppercase()
            && i > 0
            && (chars[i - 1].is_ascii_lowercase()
                || chars[i - 1].is_ascii_digit()
                || chars
                    .get(i + 1)
                    .is_some_and(|n| n.is_ascii_lowercase() && chars[i - 1].is_ascii_uppercase()));
        if boundary && !cur.is_empty() {
            words.push(std::mem::take(&mut cur));
        }
        cur.push(c);
    }
    if !cur.is_empty() {
        words.push(cur);
    }
    words
}

/// `drive_ctl` → `DriveCtl`.
pub fn upper_camel(name: &str) -> String {
    let mut s: String = words(name)
        .iter()
        .map(|w| {
            let mut cs = w.chars();
            cs.next()
                .map(|c| c.to_ascii_uppercase().to_string() + &cs.as_str().to_ascii_lowercase())
                .unwrap_or_default()
        })
        .collect();
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert_str(0, "Fb");
    }
    if s == "Self" {
        s.push('_');
    }
    s
}

/// `dError` → `d_error`, keywords escaped (`type` → `r#type`, `self` → `self_`).
pub fn snake(name: &str) -> Ident {
    let mut s = words(name)
        .iter()
        .map(|w| w.to_ascii_lowercase())
        .collect::<Vec<_>>()
        .join("_");
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, '_');
    }
    if matches!(s.as_str(), "self" | "super" | "crate" | "_") {
        s.push('_');
    }
    if KEYWORDS.contains(&s.as_str()) {
        Ident::new_raw(&s, PmSpan::call_site())
    } else {
        Ident::new(&s, PmSpan::call_site())
    }
}

fn int(v: i64) -> TokenStream {
    if v == i64::MIN {
        quote!(i64::MIN)
    } else if v < 0 {
        let l = Literal::u64_unsuffixed(v.unsigned_abs());
        quote!(-#l)
    } else {
        let l = Literal::u64_unsuffixed(v as u64);
        quote!(#l)
    }
}

fn ints<T: Copy + Into<i128>>(vs: &[T]) -> TokenStream {
    let items = vs.iter().map(|&v| {
        let v: i128 = v.into();
        int(v as i64)
    });
    quote!(&[#(#items),*])
}

fn bools(vs: &[bool]) -> TokenStream {
    quote!(&[#(#vs),*])
}

fn model_tokens(t: &Tables, rt: &TokenStream) -> TokenStream {
    let inputs = t.inputs.iter().map(|i| {
        let (breaks, anchors) = (ints(&i.breaks), ints(&i.anchors));
        let (width, shift) = (
            Literal::u8_unsuffixed(i.width),
            Literal::u8_unsuffixed(i.shift),
        );
        let (st, sl, sm, ss) = (
            ints(&i.slot_term),
            ints(&i.slot_local),
            ints(&i.slot_mu),
            ints(&i.slot_slope),
        );
        let clamp = i.clamp;
        quote! {
            #rt::Input {
                breaks: #breaks, anchors: #anchors, width: #width, shift: #shift,
                slot_term: #st, slot_local: #sl, slot_mu: #sm, slot_slope: #ss, clamp: #clamp,
            }
        }
    });
    let blocks = t.blocks.iter().map(|b| {
        let (and, or) = (Literal::u8_unsuffixed(b.and), Literal::u8_unsuffixed(b.or));
        let tables = b.tables.iter().map(|tb| {
            let (row, col, cols) = (
                Literal::u8_unsuffixed(tb.row),
                Literal::u8_unsuffixed(tb.col),
                Literal::u8_unsuffixed(tb.cols),
            );
            let cells = ints(&tb.cells);
            let (direct, sum) = (tb.direct, tb.sum);
            quote!(#rt::Table {
                row: #row, col: #col, cols: #cols, cells: #cells, direct: #direct, sum: #sum,
            })
        });
        let program = ints(&b.program);
        quote!(#rt::Block { and: #and, or: #or, tables: &[#(#tables),*], program: #program })
    });
    let outputs = t.outputs.iter().map(|o| {
        let (method, act, accu) = (
            Literal::u8_unsuffixed(o.method),
            Literal::u8_unsuffixed(o.act),
            Literal::u8_unsuffixed(o.accu),
        );
        let min = int(o.min);
        let span = Literal::u64_unsuffixed(o.span);
        let samples = Literal::u16_unsuffixed(o.samples);
        let (terms, starts, offsets, mu, ct, cp) = (
            ints(&o.terms),
            ints(&o.starts),
            ints(&o.offsets),
            ints(&o.mu),
            ints(&o.cogs_term),
            ints(&o.cogs_pos),
        );
        let default = int(o.default);
        let hold = o.hold;
        let (lc, lk) = (ints(&o.lin_coef), ints(&o.lin_const));
        let (smin, smax) = (int(o.sat_min), int(o.sat_max));
        quote! {
            #rt::Output {
                method: #method, act: #act, accu: #accu, min: #min, span: #span,
                samples: #samples, terms: #terms, starts: #starts, offsets: #offsets, mu: #mu,
                cogs_term: #ct, cogs_pos: #cp, lin_coef: #lc, lin_const: #lk,
                sat_min: #smin, sat_max: #smax, default: #default, hold: #hold,
            }
        }
    });
    let (ct, cw, cs) = (ints(&t.cons_term), ints(&t.cons_weight), bools(&t.cons_sum));
    let reads_outputs = t.reads_outputs;
    quote! {
        #rt::Model {
            inputs: &[#(#inputs),*],
            blocks: &[#(#blocks),*],
            outputs: &[#(#outputs),*],
            cons_term: #ct,
            cons_weight: #cw,
            cons_sum: #cs,
            reads_outputs: #reads_outputs,
        }
    }
}

fn range_doc(block: &FunctionBlock, v: crate::ir::Handle<crate::ir::Variable>) -> String {
    let var = &block.variables[v];
    match var.range {
        Some(r) => format!("`{}`, RANGE {} .. {}.", var.name, r.min, r.max),
        None => format!("`{}`.", var.name),
    }
}

/// Generates one block's controller, naming the runtime by the path `runtime`.
pub fn generate_block(
    block: &FunctionBlock,
    spans: Option<&SpanTable>,
    options: &GenOptions,
    runtime: &TokenStream,
) -> Result<Generated, Vec<Diagnostic>> {
    let tables = fixed::build(block, spans, options)?;
    let rt = runtime;
    let fx = tables.fixed;
    let fixed_ty: TokenStream = {
        let name = format_ident!("{}", fx.name());
        quote!(#rt::fixed::types::#name)
    };
    let raw_ty = format_ident!("{}", fx.raw_type());
    let type_name = upper_camel(&block.name);
    let ty = format_ident!("{}", type_name);
    let inputs_ty = format_ident!("{}Inputs", type_name);
    let outputs_ty = format_ident!("{}Outputs", type_name);
    let in_fields: Vec<Ident> = tables
        .input_vars
        .iter()
        .map(|&v| snake(&block.variables[v].name))
        .collect();
    let out_fields: Vec<Ident> = tables
        .output_vars
        .iter()
        .map(|&v| snake(&block.variables[v].name))
        .collect();
    let in_docs = tables.input_vars.iter().map(|&v| range_doc(block, v));
    let out_docs = tables.output_vars.iter().map(|&v| range_doc(block, v));
    let ni = Literal::usize_unsuffixed(tables.inputs.len());
    let no = Literal::usize_unsuffixed(tables.outputs.len());
    let nt = Literal::usize_unsuffixed(tables.n_terms.max(1));
    let na = Literal::usize_unsuffixed(tables.max_samples());
    let initial = tables.outputs.iter().map(|o| int(o.initial));
    let model = model_tokens(&tables, rt);
    let out_idx = (0..tables.outputs.len()).map(Literal::usize_unsuffixed);
    let doc = format!(
        " Fuzzy controller `{}`, generated by fuzzyc: `{}` fixed point, {} samples per \
         integral defuzzifier, {} bytes of tables.",
        block.name,
        fx.name(),
        tables.resolution,
        tables.table_bytes()
    );
    let in_doc = format!(" Inputs of [`{type_name}`].");
    let out_doc = format!(" Outputs of [`{type_name}`].");
    let tokens = quote! {
        #[doc = #doc]
        #[derive(Debug, Clone, PartialEq, Eq)]
        pub struct #ty {
            prev: [i64; #no],
        }

        #[doc = #in_doc]
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
        pub struct #inputs_ty {
            #( #[doc = #in_docs] pub #in_fields: #fixed_ty, )*
        }

        #[doc = #out_doc]
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
        pub struct #outputs_ty {
            #( #[doc = #out_docs] pub #out_fields: #fixed_ty, )*
        }

        impl #ty {
            /// A controller in its initial state (`NC` outputs start at 0, clamped to RANGE).
            pub const fn new() -> Self {
                Self { prev: [#(#initial),*] }
            }

            /// One evaluation. Allocation-, panic- and float-free; cost bounded by the tables.
            pub fn step(&mut self, inputs: &#inputs_ty) -> #outputs_ty {
                static MODEL: #rt::Model<'static> = #model;
                let raw: [i64; #ni] = [#(inputs.#in_fields.to_bits() as i64),*];
                let mut out = [0i64; #no];
                let mut deg = [0u32; #nt];
                let mut acc = [0u32; #nt];
                let mut cur = [0u16; #ni];
                let mut agg = [0u32; #na];
                #rt::step(
                    &MODEL,
                    &raw,
                    #rt::Scratch {
                        deg: &mut deg, acc: &mut acc, cur: &mut cur, agg: &mut agg, agg_zeroed: true,
                    },
                    &mut self.prev,
                    &mut out,
                );
                #outputs_ty {
                    #( #out_fields: #fixed_ty::from_bits(out[#out_idx] as #raw_ty), )*
                }
            }
        }

        impl Default for #ty {
            fn default() -> Self {
                Self::new()
            }
        }
    };
    Ok(Generated {
        block: block.name.clone(),
        type_name,
        tables,
        tokens,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names() {
        assert_eq!(upper_camel("drive_ctl"), "DriveCtl");
        assert_eq!(upper_camel("tipper"), "Tipper");
        assert_eq!(upper_camel("HTTPServer"), "HttpServer");
        assert_eq!(upper_camel("9x9"), "Fb9x9");
        assert_eq!(snake("dError").to_string(), "d_error");
        assert_eq!(snake("type").to_string(), "r#type");
        assert_eq!(snake("self").to_string(), "self_");
        assert_eq!(snake("Valve").to_string(), "valve");
    }

    #[test]
    fn runtime_paths() {
        for ok in [
            "::fuzzy_runtime",
            "::fuzzy::runtime",
            "crate::rt",
            " fuzzy_runtime ",
        ] {
            assert!(parse_runtime_path(ok).is_ok(), "{ok}");
        }
        for bad in ["", "fuzzy-runtime", "::", "\"x\"", "a::b,", "(::a)"] {
            let e = parse_runtime_path(bad).unwrap_err();
            assert!(e.contains("must be named by a Rust path"), "{bad}: {e}");
        }
    }

    /// A runtime path that is not a path is an error, never a silent fallback.
    #[test]
    fn generate_refuses_a_bad_runtime_path() {
        let options = GenOptions {
            runtime_path: "fuzzy-runtime".to_owned(),
            ..GenOptions::default()
        };
        let source = SourceFile::new(
            "t",
            "FUNCTION_BLOCK t VAR_INPUT x : REAL; END_VAR VAR_OUTPUT y : REAL; END_VAR \
             FUZZIFY x RANGE := (0 .. 1); TERM a := (0, 1) (1, 0); END_FUZZIFY \
             DEFUZZIFY y RANGE := (0 .. 1); TERM b := 1; METHOD : COGS; DEFAULT := 0; END_DEFUZZIFY \
             RULEBLOCK r RULE 1 : IF x IS a THEN y IS b; END_RULEBLOCK END_FUNCTION_BLOCK",
        );
        let diags = compile(&source, &options).unwrap_err();
        assert_eq!(diags[0].code, codes::BAD_OPTION);
        assert!(
            diags[0].message.contains("`fuzzy-runtime`"),
            "{}",
            diags[0].message
        );
    }
}
