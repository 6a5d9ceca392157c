//! `fuzzyc fmt --to fcl|fll|fis`: a file read, written and read again gives the same IR (spans,
//! dialect and rule numbers aside, which FLL and FIS do not have; a name for an unnamed rule
//! block, which FCL gives and announces), on every corpus `.fll`; what a target cannot express
//! is refused with a message naming the construct.
//!
//! The three round trips of `docs/language.md` §11 (FCL → FIS → FCL, FLL → FCL → FLL,
//! FIS → FLL → FIS) run over every corpus file of the source format (`rules/`,
//! `tests/conformance/`, `tests/fixtures/`) and compare *meaning* ([`meaning`]): the IR with
//! handles replaced by names and without the settings the formats place differently, plus what
//! the resolve stage decides from them under the source file's profile, plus the values the
//! interpreter computes on a grid. The written file in the middle, read under the source's
//! profile, must mean the same too. Every file is counted as carried, refused (with the
//! construct named) or not reading, and the counts and refusal reasons are asserted.

use fuzzyc::diag::SourceFile;
use fuzzyc::front::{self, FrontOptions};
use fuzzyc::ir::{Dialect, Module};
use std::path::{Path, PathBuf};

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/conformance")
}

fn read(name: &str, text: &str) -> Result<Module, String> {
    front::compile(&SourceFile::new(name, text), &FrontOptions::default())
        .map(|c| c.module)
        .map_err(|d| {
            d.iter()
                .filter(|d| d.is_error())
                .map(|d| format!("{}: {}", d.code, d.message))
                .collect::<Vec<_>>()
                .join("; ")
        })
}

/// The IR as JSON without spans, dialect and rule numbers, unnamed rule blocks named as `fmt`
/// names them.
fn comparable(module: &Module) -> serde_json::Value {
    let mut m = module.clone();
    for n in fuzzyc::fmt::namings(module) {
        let b = m.blocks.iter_mut().find(|b| b.name == n.block).unwrap();
        let h = b.rule_blocks.handles().nth(n.index).unwrap();
        b.rule_blocks.get_mut(h).name = Some(n.name);
    }
    m.dialect = Dialect::Iec;
    m.spans.clear();
    for b in &mut m.blocks {
        for (_, rb) in b.rule_blocks.iter_mut() {
            for r in &mut rb.rules {
                r.number = None;
            }
        }
    }
    serde_json::to_value(&m).unwrap()
}

fn fll_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            fll_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "fll") {
            out.push(p);
        }
    }
}

/// Corpus `.fll` files FCL cannot express, with the construct the refusal names.
const FCL_REFUSED: &[(&str, &str)] = &[
    (
        "cpp/examples/mamdani/SimpleDimmerChained.fll",
        "own resolution",
    ),
    (
        "cpp/examples/mamdani/SimpleDimmerInverse.fll",
        "own resolution",
    ),
    (
        "cpp/examples/original/mamdani/SimpleDimmerInverse.fll",
        "own resolution",
    ),
    ("cpp/examples/hybrid/tipper.fll", "lock-range"),
    ("pyfuzzylite/examples/hybrid/tipper.fll", "lock-range"),
    ("own/locks_and_tsukamoto.fll", "activation"),
    ("own/zero_degree_rules.fll", "activation"),
];

#[test]
fn fll_to_fcl_to_fll_keeps_the_ir() {
    let mut files = Vec::new();
    fll_files(&corpus().join("fuzzylite"), &mut files);
    assert_eq!(files.len(), 136);
    let (mut checked, mut refused, mut not_reading) = (0, 0, 0);
    for path in &files {
        let rel = path
            .strip_prefix(corpus().join("fuzzylite"))
            .unwrap()
            .display()
            .to_string();
        let text = std::fs::read_to_string(path).unwrap();
        let Ok(original) = read(&rel, &text) else {
            assert!(rel.contains("juggler"), "{rel} does not read");
            not_reading += 1;
            continue;
        };
        // FLL → FLL.
        let fll = fuzzyc::export::to_fll(&original).unwrap_or_else(|e| panic!("{rel}: {e:?}"));
        let again = read("again.fll", &fll).unwrap_or_else(|e| panic!("{rel}: {e}\n{fll}"));
        assert_eq!(
            comparable(&again),
            comparable(&original),
            "{rel}: FLL → FLL\n{fll}"
        );
        // FLL → FCL → FLL.
        let refusals = fuzzyc::export::fcl_refusals(&original);
        if let Some((_, what)) = FCL_REFUSED.iter().find(|(f, _)| *f == rel) {
            assert!(
                refusals.iter().any(|r| r.contains(what)),
                "{rel}: expected a refusal naming {what}: {refusals:?}"
            );
            refused += 1;
            continue;
        }
        assert!(refusals.is_empty(), "{rel}: {refusals:?}");
        let fcl = fuzzyc::fmt::to_iec(&fuzzyc::export::numbered_for_fcl(&original));
        let via_fcl = read("via.fcl", &fcl).unwrap_or_else(|e| panic!("{rel}: {e}\n{fcl}"));
        assert_eq!(
            comparable(&via_fcl),
            comparable(&original),
            "{rel}: FLL → FCL\n{fcl}"
        );
        let fll2 = fuzzyc::export::to_fll(&via_fcl).unwrap_or_else(|e| panic!("{rel}: {e:?}"));
        let back = read("back.fll", &fll2).unwrap_or_else(|e| panic!("{rel}: {e}\n{fll2}"));
        assert_eq!(
            comparable(&back),
            comparable(&original),
            "{rel}: FLL → FCL → FLL"
        );
        checked += 1;
    }
    eprintln!("{checked} round trips, {refused} refused, {not_reading} do not read");
    assert_eq!((checked, refused, not_reading), (126, 7, 3));
}

#[test]
fn fis_text_of_a_mamdani_file() {
    let path = corpus().join("fuzzylite/pyfuzzylite/examples/mamdani/simple_dimmer.fll");
    let m = read("d.fll", &std::fs::read_to_string(path).unwrap()).unwrap();
    let fis = fuzzyc::export::to_fis(&m).unwrap();
    for line in [
        "[System]",
        "Name='SimpleDimmer'",
        "Type='mamdani'",
        "Version=2.0",
        "NumInputs=1",
        "NumOutputs=1",
        "NumRules=3",
        "AndMethod='min'",
        "ImpMethod='min'",
        "AggMethod='max'",
        "DefuzzMethod='centroid'",
        "[Input1]",
        "Range=[0 1]",
        "NumMFs=3",
        "MF1='DARK':'trimf',[0 0.25 0.5]",
        "[Output1]",
        "[Rules]",
        "1, 3 (1) : 1",
        "3, 1 (1) : 1",
    ] {
        assert!(fis.lines().any(|l| l == line), "missing `{line}` in\n{fis}");
    }
}

#[test]
fn fis_text_of_a_sugeno_rule_with_not_and_or() {
    let fll = "Engine: e
InputVariable: a
  range: 0 1
  term: lo Triangle 0 0 1
  term: hi Triangle 0 1 1
InputVariable: b
  range: 0 1
  term: lo Gaussian 0 0.2
OutputVariable: y
  range: 0 1
  aggregation: none
  defuzzifier: WeightedAverage
  default: nan
  term: k Constant 0.5
  term: l Linear 1 2 3
RuleBlock: r
  conjunction: Minimum
  disjunction: Maximum
  implication: none
  rule: if a is not hi or b is lo then y is l with 0.5
  rule: if b is lo then y is k
";
    let m = read("s.fll", fll).unwrap();
    let fis = fuzzyc::export::to_fis(&m).unwrap();
    assert!(fis.contains("Type='sugeno'"), "{fis}");
    assert!(fis.contains("DefuzzMethod='wtaver'"), "{fis}");
    assert!(fis.contains("MF1='lo':'gaussmf',[0.2 0]"), "{fis}");
    assert!(fis.contains("MF2='l':'linear',[1 2 3]"), "{fis}");
    assert!(fis.contains("-2 1, 2 (0.5) : 2"), "{fis}");
    assert!(fis.contains("0 1, 1 (1) : 1"), "{fis}");
}

#[test]
fn targets_refuse_what_they_cannot_express_naming_it() {
    let fll = "Engine: e
InputVariable: a
  range: 0 1
  term: lo Spike 0 1
OutputVariable: y
  range: 0 1
  aggregation: Maximum
  defuzzifier: Centroid
  default: nan
  term: k Triangle 0 0.5 1
RuleBlock: r
  implication: Minimum
  activation: Highest 2
  rule: if a is seldom lo then y is k
";
    let m = read("h.fll", fll).unwrap();
    let fis = fuzzyc::export::to_fis(&m).unwrap_err().join("\n");
    assert!(fis.contains("`Spike`"), "{fis}");
    assert!(fis.contains("the hedge `seldom` in a condition"), "{fis}");
    assert!(fis.contains("Highest 2"), "{fis}");
    let fcl = fuzzyc::export::fcl_refusals(&m).join("\n");
    assert!(fcl.contains("`Highest 2` activation"), "{fcl}");
    // FLL writes it all, and reads back the same.
    let again = read("h2.fll", &fuzzyc::export::to_fll(&m).unwrap()).unwrap();
    assert_eq!(comparable(&again), comparable(&m));
    // A RULETABLE is expanded into FLL rules; an IEC singleton is refused.
    let fcl_text = "FUNCTION_BLOCK t
VAR_INPUT a : REAL; b : REAL; END_VAR
VAR_OUTPUT y : REAL; END_VAR
FUZZIFY a RANGE := (0 .. 1); TERM lo := TRIAN 0 0 1; TERM hi := TRIAN 0 1 1; END_FUZZIFY
FUZZIFY b RANGE := (0 .. 1); TERM lo := TRIAN 0 0 1; TERM hi := TRIAN 0 1 1; END_FUZZIFY
DEFUZZIFY y RANGE := (0 .. 1); TERM s := TRIAN 0 0 1; TERM m := TRIAN 0 1 1; METHOD : COG; DEFAULT := 0; END_DEFUZZIFY
RULEBLOCK r AND : MIN; ACT : MIN; ACCU : MAX;
RULETABLE IF a AND b THEN y
    lo hi ;
  lo : s m ;
  hi : m s ;
END_RULETABLE
END_RULEBLOCK
END_FUNCTION_BLOCK
";
    let m = read("t.fcl", fcl_text).unwrap();
    let fll = fuzzyc::export::to_fll(&m).unwrap();
    assert_eq!(fll.matches("  rule: if ").count(), 4, "{fll}");
    let back = read("t.fll", &fll).unwrap();
    let mut with_accu = comparable(&m);
    // FLL puts the rule block's ACCU on the output it aggregates.
    with_accu["blocks"][0]["rule_blocks"][0]["accu"] = serde_json::Value::Null;
    with_accu["blocks"][0]["variables"][2]["defuzz"]["accu"] = "Max".into();
    assert_eq!(comparable(&back), with_accu);
    let single = fcl_text
        .replace("TERM s := TRIAN 0 0 1;", "TERM s := 0.5;")
        .replace("TERM m := TRIAN 0 1 1;", "TERM m := 1;")
        .replace("METHOD : COG", "METHOD : COGS");
    let m = read("s.fcl", &single).unwrap();
    let e = fuzzyc::export::to_fll(&m).unwrap_err().join("\n");
    assert!(e.contains("term `s` is an IEC singleton"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// The round trips, compared by meaning (`docs/language.md` §11, "Round trips").

use fuzzyc::interp::{Engine, EngineOptions};
use fuzzyc::ir::{Antecedent, DefaultValue, FunctionBlock, Semantics};
use serde_json::{Value as J, json};
use std::collections::BTreeMap;

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Format {
    Fcl,
    Fll,
    Fis,
}

impl Format {
    fn ext(self) -> &'static str {
        match self {
            Format::Fcl => "fcl",
            Format::Fll => "fll",
            Format::Fis => "fis",
        }
    }

    /// What `fuzzyc fmt --to` writes.
    fn write(self, m: &Module) -> Result<String, Vec<String>> {
        match self {
            Format::Fcl => {
                let refusals = fuzzyc::export::fcl_refusals(m);
                if refusals.is_empty() {
                    Ok(fuzzyc::fmt::to_iec(&fuzzyc::export::numbered_for_fcl(m)))
                } else {
                    Err(refusals)
                }
            }
            Format::Fll => fuzzyc::export::to_fll(m),
            Format::Fis => fuzzyc::export::to_fis(m),
        }
    }
}

/// Every file of the corpus with extension `ext`: `rules/`, `tests/conformance/`,
/// `tests/fixtures/`, as (path from the workspace root, text).
fn corpus_files(ext: &str) -> Vec<(String, String)> {
    fn walk(dir: &Path, ext: &str, out: &mut Vec<PathBuf>) {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| e.ok().map(|e| e.path()))
            .collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, ext, out);
            } else if p.extension().is_some_and(|e| e == ext) {
                out.push(p);
            }
        }
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut paths = Vec::new();
    for d in ["rules", "tests/conformance", "tests/fixtures"] {
        walk(&root.join(d), ext, &mut paths);
    }
    paths
        .into_iter()
        .map(|p| {
            let rel = p.strip_prefix(&root).unwrap().display().to_string();
            let text = String::from_utf8_lossy(&std::fs::read(&p).unwrap()).into_owned();
            (rel, text)
        })
        .collect()
}

fn cond(b: &FunctionBlock, a: &Antecedent) -> J {
    match a {
        Antecedent::Is { var, term, hedges } => json!({
            "is": [b.variables[*var].name, b.terms[*term].name],
            "hedges": serde_json::to_value(hedges).unwrap(),
        }),
        Antecedent::Not { arg } => json!({ "not": cond(b, arg) }),
        Antecedent::And { lhs, rhs } => json!({ "and": [cond(b, lhs), cond(b, rhs)] }),
        Antecedent::Or { lhs, rhs } => json!({ "or": [cond(b, lhs), cond(b, rhs)] }),
    }
}

/// What a block means under `sem`, in a form two formats can agree on: the IR with handles
/// replaced by names, without rule numbers, rule-block names and the settings the formats place
/// differently (`AND`/`OR`/`ACT`/`ACCU` in the rule block or on the output, `METHOD`,
/// `DEFAULT`), and instead of those the resolve stage's decisions under `sem`: each rule
/// block's operators and per-output `ACCU`, each output's method, universe, what it takes when
/// nothing fired, locks and resolution, and the codes of what the profile refuses. `DEFAULT :=
/// NaN` and no `DEFAULT` are one: every profile treats them alike (language.md §6, §10).
fn block_meaning(b: &FunctionBlock, sem: Semantics) -> J {
    let vars: Vec<J> = b
        .inputs()
        .chain(b.outputs())
        .map(|(_, v)| {
            let terms: Vec<J> = v
                .terms
                .iter()
                .map(|t| {
                    let t = &b.terms[*t];
                    json!({
                        "name": t.name,
                        "shape": serde_json::to_value(&t.shape).unwrap(),
                        "height": fuzzyc::fmt::number(t.height),
                    })
                })
                .collect();
            json!({
                "name": v.name,
                "kind": serde_json::to_value(v.kind).unwrap(),
                "range": serde_json::to_value(v.range).unwrap(),
                "enabled": v.enabled,
                "lock_range": v.lock_range,
                "terms": terms,
            })
        })
        .collect();
    let rule_blocks: Vec<J> = b
        .rule_blocks
        .iter()
        .map(|(_, rb)| {
            let rules: Vec<J> = rb
                .rules
                .iter()
                .map(|r| {
                    let then: Vec<J> = r
                        .consequents
                        .iter()
                        .map(|c| {
                            json!({
                                "is": [b.variables[c.var].name, b.terms[c.term].name],
                                "hedges": serde_json::to_value(&c.hedges).unwrap(),
                                "complement": c.complement,
                                "weight": fuzzyc::fmt::number(c.weight),
                            })
                        })
                        .collect();
                    json!({ "if": cond(b, &r.antecedent), "then": then })
                })
                .collect();
            json!({
                "enabled": rb.enabled,
                "activation": format!("{:?}", rb.activation),
                "rules": rules,
            })
        })
        .collect();
    let (r, findings) = fuzzyc::resolve::resolve_all(
        b,
        &EngineOptions {
            semantics: sem,
            resolution: None,
        },
    );
    let outputs: Vec<J> = r
        .outputs
        .iter()
        .map(|o| {
            let default = match o.default {
                DefaultValue::Value(x) if x.is_nan() => DefaultValue::Missing,
                d => d,
            };
            json!({
                "var": b.variables[o.var].name,
                "method": format!("{:?}", o.method),
                "universe": format!("{:?}", o.universe),
                "concluded": o.concluded,
                "default": format!("{default:?}"),
                "lock_previous": o.lock_previous,
                "lock_range": o.lock_range,
                "bare": o.bare,
                "resolution": o.resolution,
            })
        })
        .collect();
    let operators: Vec<String> = r.rule_blocks.iter().map(|rb| format!("{rb:?}")).collect();
    let mut codes: Vec<&str> = findings.iter().map(|f| f.code).collect();
    codes.sort();
    json!({
        "name": b.name,
        "variables": vars,
        "rule_blocks": rule_blocks,
        "resolved": {
            "resolution": r.resolution,
            "outputs": outputs,
            "operators": operators,
            "refused": codes,
        },
    })
}

fn meaning(m: &Module, sem: Semantics) -> J {
    J::Array(m.blocks.iter().map(|b| block_meaning(b, sem)).collect())
}

/// The outputs (as bits) of every block of `m` under `sem` on a grid over `like`'s inputs
/// (10 % beyond each range on either side), rows in order on one engine; the inputs and
/// outputs are matched by name, so the variables' order may differ between formats. `Err`:
/// the codes of the profile's refusal.
fn values(m: &Module, like: &Module, sem: Semantics) -> Vec<Result<Vec<u64>, Vec<&'static str>>> {
    let opts = EngineOptions {
        semantics: sem,
        resolution: None,
    };
    m.blocks
        .iter()
        .zip(&like.blocks)
        .map(|(b, lb)| {
            let mut engine =
                Engine::new(b, &opts).map_err(|e| e.iter().map(|f| f.code).collect::<Vec<_>>())?;
            let axes: Vec<(String, Vec<f64>)> = lb
                .inputs()
                .map(|(_, v)| {
                    let inputs = lb.inputs().count() as f64;
                    let n = (64f64.powf(1.0 / inputs).floor() as usize).max(2);
                    let (lo, hi) = match v.range {
                        Some(r) if r.min.is_finite() && r.max.is_finite() => (r.min, r.max),
                        _ => (-1.0, 1.0),
                    };
                    let w = hi - lo;
                    let pts = (0..n)
                        .map(|i| lo - 0.1 * w + 1.2 * w * i as f64 / (n - 1) as f64)
                        .collect();
                    (v.name.clone(), pts)
                })
                .collect();
            let rows: usize = axes.iter().map(|(_, p)| p.len()).product();
            let names = engine.input_names().to_vec();
            let out_names = engine.output_names().to_vec();
            let mut order: Vec<&str> = lb.outputs().map(|(_, v)| v.name.as_str()).collect();
            order.sort();
            let mut bits = Vec::new();
            let mut input = vec![0.0; names.len()];
            let mut output = vec![0.0; out_names.len()];
            for row in 0..rows {
                let mut k = row;
                for (name, pts) in axes.iter().rev() {
                    let x = pts[k % pts.len()];
                    k /= pts.len();
                    let i = names.iter().position(|n| n == name).expect("same inputs");
                    input[i] = x;
                }
                engine.evaluate(&input, &mut output);
                for o in &order {
                    let i = out_names.iter().position(|n| n == o).expect("same outputs");
                    let v = output[i];
                    bits.push(if v.is_nan() { u64::MAX } else { v.to_bits() });
                }
            }
            Ok(bits)
        })
        .collect()
}

/// Where a round trip of one file ended.
#[derive(Default, Debug)]
struct Tally {
    /// Carried there and back with the same meaning.
    carried: usize,
    /// … of which the IR read back is also the same as read first (handles and all).
    exact: usize,
    /// Refused by the target: files.
    refused: usize,
    /// Refused constructs ([`category`]) → files.
    reasons: BTreeMap<String, usize>,
    /// Written to the other format and read back, refused on the way back: files.
    refused_back: usize,
    /// Their reasons → files.
    back_reasons: BTreeMap<String, usize>,
    /// Files that do not read (defective on purpose), with their first error code.
    not_reading: Vec<(String, String)>,
}

/// Counts each reason of a file's refusal once; every refusal names what it refuses.
fn tally_refusals(
    reasons: &mut BTreeMap<String, usize>,
    rel: &str,
    refusals: &[String],
    names: &[&str],
) {
    assert!(!refusals.is_empty(), "{rel}: an empty refusal");
    let mut seen = Vec::new();
    for r in refusals {
        assert!(
            r.contains('`') || r.contains("function block"),
            "{rel}: a refusal naming nothing: {r}"
        );
        let k = category(&reason(r, names));
        if !seen.contains(&k) {
            *reasons.entry(k.clone()).or_default() += 1;
            seen.push(k);
        }
    }
}

/// A refusal's reason without the names and numbers of the file (`…`, `N`): its template.
fn reason(message: &str, names: &[&str]) -> String {
    let mut out = String::new();
    for (i, part) in message.split('`').enumerate() {
        if i % 2 == 0 {
            let words: Vec<&str> = part
                .split(' ')
                .map(|w| {
                    if w.chars().next().is_some_and(|c| c.is_ascii_digit()) {
                        "N"
                    } else {
                        w
                    }
                })
                .collect();
            out.push_str(&words.join(" "));
        } else if names.contains(&part) {
            out.push_str("`…`");
        } else if let Some(v) = part.strip_prefix("DEFAULT := ") {
            let _ = v;
            out.push_str("`DEFAULT := …`");
        } else {
            out.push('`');
            out.push_str(part);
            out.push('`');
        }
    }
    out
}

/// The construct a refusal's reason is about (a file counts once per construct).
fn category(reason: &str) -> String {
    const CATEGORIES: &[(&str, &str)] = &[
        ("no default value", "a DEFAULT value"),
        ("keeps its last value", "NC / lock-previous"),
        ("has no RANGE", "a variable without RANGE"),
        ("has no membership function", "a term shape"),
        ("has a parameter that is a variable", "a term shape"),
        ("the hedge", "a hedge"),
        ("numeric hedge", "a hedge"),
        ("the AND", "an operator"),
        ("the OR", "an operator"),
        ("the aggregation", "an operator"),
        ("the implication", "an operator"),
        ("rule blocks: ", "several rule blocks"),
        ("function blocks: ", "several function blocks"),
        ("mixes `and` and `or`", "a rule form"),
        ("names input", "a rule form"),
        ("a condition on an output", "a rule form"),
        ("is Mamdani or Sugeno", "one method per system"),
        ("defuzzified differently", "one method per system"),
        ("aggregated differently", "one method per system"),
        ("has no such method", "a defuzzifier"),
        ("has no resolution", "a resolution"),
        ("own resolution", "a resolution"),
        ("is disabled", "a disabled variable"),
        ("lock-range", "lock-range"),
        ("not a name", "a name"),
        ("has no ACCU", "no ACCU"),
        ("negated conclusion", "a negated conclusion"),
        ("activation", "an activation method"),
    ];
    CATEGORIES
        .iter()
        .find(|(k, _)| reason.contains(k))
        .map(|(_, c)| (*c).to_owned())
        .unwrap_or_else(|| panic!("a refusal of no known kind: {reason}"))
}

/// The names a module gives: blocks, variables, terms, rule blocks.
fn names(m: &Module) -> Vec<&str> {
    let mut out = Vec::new();
    for b in &m.blocks {
        out.push(b.name.as_str());
        out.extend(b.variables.iter().map(|(_, v)| v.name.as_str()));
        out.extend(b.terms.iter().map(|(_, t)| t.name.as_str()));
        out.extend(
            b.rule_blocks
                .iter()
                .filter_map(|(_, rb)| rb.name.as_deref()),
        );
    }
    out
}

fn assert_same(what: &str, rel: &str, got: &J, want: &J, text: &str) {
    if got != want {
        let (g, w) = (
            serde_json::to_string_pretty(got).unwrap(),
            serde_json::to_string_pretty(want).unwrap(),
        );
        let diff: Vec<String> = similar_lines(&w, &g);
        panic!(
            "{rel}: {what} means something else\n{}\n--- written:\n{text}",
            diff.join("\n")
        );
    }
}

/// The lines of `want` and `got` that differ, in order (a small diff for the message).
fn similar_lines(want: &str, got: &str) -> Vec<String> {
    let (w, g): (Vec<&str>, Vec<&str>) = (want.lines().collect(), got.lines().collect());
    let mut out = Vec::new();
    for i in 0..w.len().max(g.len()) {
        let (a, b) = (w.get(i).copied(), g.get(i).copied());
        if a != b {
            out.push(format!("  line {i}: want {a:?}\n          got  {b:?}"));
            if out.len() >= 8 {
                break;
            }
        }
    }
    out
}

/// `src` → `via` → `src` on every corpus file of `src`'s format, the meaning compared under the
/// source file's profile at both steps.
fn round_trips(src: Format, via: Format) -> Tally {
    let mut t = Tally::default();
    for (rel, text) in corpus_files(src.ext()) {
        let original = match front::compile(&SourceFile::new(&rel, &text), &FrontOptions::default())
        {
            Ok(c) => c.module,
            Err(d) => {
                let code = d.iter().find(|d| d.is_error()).map_or("", |d| d.code);
                t.not_reading.push((rel, code.to_owned()));
                continue;
            }
        };
        let sem = Semantics::from(original.dialect);
        let want = meaning(&original, sem);
        let want_values = values(&original, &original, sem);
        let written = match via.write(&original) {
            Ok(w) => w,
            Err(refusals) => {
                tally_refusals(&mut t.reasons, &rel, &refusals, &names(&original));
                t.refused += 1;
                continue;
            }
        };
        let there = read(&format!("there.{}", via.ext()), &written).unwrap_or_else(|e| {
            panic!("{rel}: the written {:?} does not read: {e}\n{written}", via)
        });
        assert_same(
            &format!("{via:?}"),
            &rel,
            &meaning(&there, sem),
            &want,
            &written,
        );
        assert!(
            values(&there, &original, sem) == want_values,
            "{rel}: the written {via:?} computes other values under {sem:?}\n{written}"
        );
        // The `.fis` reader reads fuzzylite's extensions (`rampmf`, `hybrid`, …) that MATLAB
        // cannot and the `.fis` writer refuses: such a file does not come back.
        let back_text = match src.write(&there) {
            Ok(text) => text,
            Err(refusals) => {
                tally_refusals(&mut t.back_reasons, &rel, &refusals, &names(&there));
                t.refused_back += 1;
                continue;
            }
        };
        let back = read(&format!("back.{}", src.ext()), &back_text).unwrap_or_else(|e| {
            panic!("{rel}: the {src:?} written back does not read: {e}\n{back_text}")
        });
        assert_same(
            &format!("{via:?} → {src:?}"),
            &rel,
            &meaning(&back, sem),
            &want,
            &back_text,
        );
        assert!(
            values(&back, &original, sem) == want_values,
            "{rel}: {via:?} → {src:?} computes other values under {sem:?}\n{back_text}"
        );
        t.carried += 1;
        if comparable(&back) == comparable(&original) {
            t.exact += 1;
        }
    }
    eprintln!(
        "{src:?} → {via:?} → {src:?}: {} carried ({} with the identical IR), {} refused, {} do not read",
        t.carried,
        t.exact,
        t.refused,
        t.not_reading.len()
    );
    for (r, n) in &t.reasons {
        eprintln!("  {n:4} {r}");
    }
    eprintln!("{} refused on the way back", t.refused_back);
    for (r, n) in &t.back_reasons {
        eprintln!("  {n:4} {r}");
    }
    for (f, c) in &t.not_reading {
        eprintln!("  not reading: {f} ({c})");
    }
    t
}

/// What a direction must give: counts, refused constructs → files (on the way there, and
/// back), and the files that do not read with their first error code.
struct Expected {
    carried: usize,
    exact: usize,
    refused: &'static [(&'static str, usize)],
    refused_files: usize,
    refused_back: &'static [(&'static str, usize)],
    refused_back_files: usize,
    not_reading: &'static [(&'static str, &'static str)],
}

fn expect(t: &Tally, e: &Expected) {
    let map = |v: &[(&str, usize)]| -> BTreeMap<String, usize> {
        v.iter().map(|(k, n)| ((*k).to_owned(), *n)).collect()
    };
    let not_reading: Vec<(&str, &str)> = t
        .not_reading
        .iter()
        .map(|(f, c)| (f.as_str(), c.as_str()))
        .collect();
    assert_eq!(
        (
            t.carried,
            t.exact,
            t.refused,
            &t.reasons,
            t.refused_back,
            &t.back_reasons,
            not_reading.as_slice()
        ),
        (
            e.carried,
            e.exact,
            e.refused_files,
            &map(e.refused),
            e.refused_back_files,
            &map(e.refused_back),
            e.not_reading
        )
    );
}

/// Defective on purpose (docs/conformance.md): nine output terms named `out1mf`; a continuous
/// term under COGS (jFuzzyLogic throws too).
const FCL_NOT_READING: &[(&str, &str)] = &[
    (
        "tests/conformance/fuzzylite/cpp/examples/takagi-sugeno/matlab/juggler.fcl",
        "E0104",
    ),
    ("tests/conformance/jfuzzylogic/tests/junit1.fcl", "E0304"),
    ("tests/conformance/jfuzzylogic/tests/junit2.fcl", "E0304"),
];

#[test]
fn fcl_to_fis_to_fcl_keeps_the_meaning() {
    let t = round_trips(Format::Fcl, Format::Fis);
    expect(
        &t,
        &Expected {
            carried: 38,
            exact: 0,
            refused_files: 112,
            refused: &[
                ("NC / lock-previous", 2),
                ("a DEFAULT value", 69),
                ("a defuzzifier", 4),
                ("a disabled variable", 2),
                ("a hedge", 8),
                ("a resolution", 3),
                ("a rule form", 16),
                ("a term shape", 84),
                ("a variable without RANGE", 61),
                ("an operator", 11),
                ("one method per system", 5),
                ("several function blocks", 1),
                ("several rule blocks", 3),
            ],
            refused_back_files: 0,
            refused_back: &[],
            not_reading: FCL_NOT_READING,
        },
    );
}

#[test]
fn fll_to_fcl_to_fll_keeps_the_meaning() {
    let t = round_trips(Format::Fll, Format::Fcl);
    expect(
        &t,
        &Expected {
            carried: 126,
            exact: 126,
            refused_files: 7,
            refused: &[
                ("a resolution", 3),
                ("lock-range", 2),
                ("an activation method", 2),
            ],
            refused_back_files: 0,
            refused_back: &[],
            not_reading: &[
                (
                    "tests/conformance/fuzzylite/cpp/examples/original/takagi-sugeno/matlab/juggler.fll",
                    "E0104",
                ),
                (
                    "tests/conformance/fuzzylite/cpp/examples/takagi-sugeno/matlab/juggler.fll",
                    "E0104",
                ),
                (
                    "tests/conformance/fuzzylite/pyfuzzylite/examples/takagi_sugeno/matlab/juggler.fll",
                    "E0104",
                ),
            ],
        },
    );
}

/// Each with its reason in docs/conformance.md ("`.fis` files that do not read").
const FIS_NOT_READING: &[(&str, &str)] = &[
    (
        "tests/conformance/fuzzylite/cpp/examples/mamdani/Laundry.fis",
        "E0121",
    ),
    (
        "tests/conformance/fuzzylite/cpp/examples/mamdani/SimpleDimmerChained.fis",
        "E0121",
    ),
    (
        "tests/conformance/fuzzylite/cpp/examples/mamdani/SimpleDimmerInverse.fis",
        "E0121",
    ),
    (
        "tests/conformance/fuzzylite/cpp/examples/original/mamdani/AllTerms.fis",
        "E0020",
    ),
    (
        "tests/conformance/fuzzylite/cpp/examples/original/takagi-sugeno/approximation.fis",
        "E0020",
    ),
    (
        "tests/conformance/fuzzylite/cpp/examples/original/takagi-sugeno/matlab/juggler.fis",
        "E0205",
    ),
    (
        "tests/conformance/fuzzylite/cpp/examples/original/takagi-sugeno/matlab/slcp1.fis",
        "E0020",
    ),
    (
        "tests/conformance/fuzzylite/cpp/examples/original/takagi-sugeno/matlab/sltbu.fis",
        "E0006",
    ),
    (
        "tests/conformance/fuzzylite/cpp/examples/original/tsukamoto/tsukamoto.fis",
        "E0020",
    ),
    (
        "tests/conformance/fuzzylite/cpp/examples/takagi-sugeno/approximation.fis",
        "E0020",
    ),
    (
        "tests/conformance/fuzzylite/cpp/examples/takagi-sugeno/matlab/juggler.fis",
        "E0205",
    ),
];

#[test]
fn fis_to_fll_to_fis_keeps_the_meaning() {
    let t = round_trips(Format::Fis, Format::Fll);
    expect(
        &t,
        &Expected {
            carried: 56,
            exact: 56,
            refused_files: 18,
            refused: &[("a hedge", 6), ("a name", 15), ("a negated conclusion", 1)],
            refused_back_files: 6,
            refused_back: &[("a term shape", 6), ("one method per system", 2)],
            not_reading: FIS_NOT_READING,
        },
    );
}

/// The comparison tells apart what means something else and only that: an ACCU moved from the
/// rule block to the output is the same meaning, another ACCU or another term parameter is not,
/// and no DEFAULT is `DEFAULT := NaN`.
#[test]
fn meaning_is_placement_free_and_strict() {
    let fcl = |accu_rb: &str, accu_out: &str, peak: &str, default: &str| {
        format!(
            "FUNCTION_BLOCK t
VAR_INPUT a : REAL; END_VAR
VAR_OUTPUT y : REAL; END_VAR
FUZZIFY a RANGE := (0 .. 1); TERM lo := TRIAN 0 0 1; TERM hi := TRIAN 0 1 1; END_FUZZIFY
DEFUZZIFY y RANGE := (0 .. 1); TERM s := TRIAN 0 {peak} 1; TERM m := TRIAN 0 1 1; METHOD : COG; {accu_out} {default} END_DEFUZZIFY
RULEBLOCK r AND : MIN; ACT : MIN; {accu_rb}
RULE 1 : IF a IS lo THEN y IS s;
RULE 2 : IF a IS hi THEN y IS m;
END_RULEBLOCK
END_FUNCTION_BLOCK
"
        )
    };
    let m = |t: &str| read("t.fcl", t).unwrap_or_else(|e| panic!("{e}\n{t}"));
    let base = m(&fcl("ACCU : MAX;", "", "0.5", ""));
    let sem = Semantics::Fuzzylite;
    let on_output = m(&fcl("", "ACCU : MAX;", "0.5", ""));
    assert_ne!(comparable(&base), comparable(&on_output));
    assert_eq!(meaning(&base, sem), meaning(&on_output, sem));
    assert_eq!(values(&base, &base, sem), values(&on_output, &base, sem));
    let sum = m(&fcl("ACCU : BSUM;", "", "0.5", ""));
    assert_ne!(meaning(&base, sem), meaning(&sum, sem));
    let moved = m(&fcl("ACCU : MAX;", "", "0.25", ""));
    assert_ne!(meaning(&base, sem), meaning(&moved, sem));
    assert_ne!(values(&base, &base, sem), values(&moved, &base, sem));
    let nan = m(&fcl("ACCU : MAX;", "", "0.5", "DEFAULT := NAN;"));
    assert_eq!(meaning(&base, sem), meaning(&nan, sem));
    let zero = m(&fcl("ACCU : MAX;", "", "0.5", "DEFAULT := 0;"));
    assert_ne!(meaning(&base, sem), meaning(&zero, sem));
}

/// A Sugeno output the file aggregates by no ACCU is summed under fuzzylite: the `.fis`
/// writer writes what the file's profile takes (`sum`), not `max` (what fuzzylite's own FIS
/// exporter writes, so that its exports of such files mean less: docs/conformance.md).
#[test]
fn the_fis_writer_writes_the_profiles_aggregation() {
    let fll = "Engine: e
InputVariable: a
  range: 0 1
  term: lo Triangle 0 0 1
OutputVariable: y
  range: 0 1
  aggregation: none
  defuzzifier: WeightedAverage
  default: nan
  term: k Constant 0.5
RuleBlock: r
  implication: none
  rule: if a is lo then y is k
";
    let fis = fuzzyc::export::to_fis(&read("s.fll", fll).unwrap()).unwrap();
    assert!(fis.contains("AggMethod='sum'"), "{fis}");
    // A Mamdani output without aggregation has none to write: fuzzylite evaluates it not
    // (E0609), and `max` would give it a meaning.
    let mamdani = fll
        .replace("WeightedAverage", "Centroid")
        .replace("k Constant 0.5", "k Triangle 0 0.5 1")
        .replace("implication: none", "implication: Minimum");
    let e = fuzzyc::export::to_fis(&read("m.fll", &mamdani).unwrap())
        .unwrap_err()
        .join("\n");
    assert!(e.contains("output `y` has no ACCU"), "{e}");
}

/// MATLAB quotes its names; FCL and FLL read identifiers only: refused, naming it.
#[test]
fn names_the_target_cannot_read_are_refused() {
    let fis = "[System]
Name='tip-calc'
Type='mamdani'
NumInputs=1
NumOutputs=1
NumRules=1
AndMethod='min'
OrMethod='max'
ImpMethod='min'
AggMethod='max'
DefuzzMethod='centroid'

[Input1]
Name='Food Quality'
Range=[0 10]
NumMFs=1
MF1='if':'trimf',[0 5 10]

[Output1]
Name='tip'
Range=[0 30]
NumMFs=1
MF1='cheap':'trimf',[0 5 10]

[Rules]
1, 1 (1) : 1
";
    let m = read("n.fis", fis).unwrap();
    let fll = fuzzyc::export::to_fll(&m).unwrap_err().join("\n");
    for want in [
        "function block `tip-calc` is not a name FLL can read",
        "variable `Food Quality` is not a name FLL can read",
        "term `if` is not a name FLL can read",
    ] {
        assert!(fll.contains(want), "{want} in {fll}");
    }
    let fcl = fuzzyc::export::fcl_refusals(&m).join("\n");
    assert!(
        fcl.contains("term `if` is not a name FCL can read"),
        "{fcl}"
    );
}
