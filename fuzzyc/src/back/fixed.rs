//! The host-side fixed-point engine and the table builder it shares with [`super::rust`].
//!
//! [`build`] turns a checked [`FunctionBlock`] into [`Tables`]: the fuzzification partitions,
//! rule tables and programs, and the sampled output terms of a [`fuzzy_runtime::Model`]. The
//! code generator prints these tables as `static` data; [`FixedEngine`] keeps them in memory
//! and calls the very same [`fuzzy_runtime::step`], so both are one computation, bit for bit.

use super::shapes;
use crate::diag::Diagnostic;
use crate::ir;
use crate::ir::{
    Antecedent, DefaultValue, DefuzzMethod, FunctionBlock, Handle, Hedge, SNorm, Semantics, Shape,
    Span, SpanTable, TNorm, Term, VarKind, Variable,
};
use crate::resolve::{self, Method, Resolved};
use fuzzy_runtime::model::{self as rt, NONE, method, op};
use fuzzy_runtime::ops::{hedge, snorm, tnorm};
use fuzzy_runtime::{Mu, ONE};
use std::collections::HashMap;

/// Samples of the output universe used when neither the file (`OPTION RESOLUTION`) nor the
/// caller chooses (and no output uses COA). 32 is the MCU-cost choice: the per-step cost of an
/// integral defuzzifier is dominated by the samples (≈ 10 instructions each), and 32 midpoint
/// samples still give every term of a 9-term output partition 7 samples of support. Files that
/// need more set `OPTION RESOLUTION` or `resolution = N`.
pub const DEFAULT_RESOLUTION: u32 = 32;

/// The default resolution of a block with a COA output. COA returns one sample, and where two
/// samples are nearly tied (the running sum passes half the total between them) any rounding
/// difference from the f64 interpreter picks the neighbour: an error of one sample width,
/// `range / n`. 1024 samples keep that under 0.1 % of the range (1000 would not, by the
/// rounding of the result).
pub const COA_RESOLUTION: u32 = 1024;

/// The resolution used for `resolved`: the caller's, else the file's `OPTION RESOLUTION`, else
/// under the `matlab` and `octave` profiles the toolbox's 101 samples (which resolve supplies,
/// [`resolve::TOOLBOX_RESOLUTION`]), else [`COA_RESOLUTION`] when an output uses COA, else
/// [`DEFAULT_RESOLUTION`].
pub fn resolution(resolved: &Resolved) -> u32 {
    let coa = resolved
        .outputs
        .iter()
        .any(|o| o.method == Method::Integral(DefuzzMethod::Coa));
    resolved.resolution.unwrap_or(if coa {
        COA_RESOLUTION
    } else {
        DEFAULT_RESOLUTION
    })
}

/// Stable codes of the code generator's diagnostics (E07xx; defined in the registry
/// [`crate::codes`]).
pub mod codes {
    pub use crate::codes::{
        GEN_BAD_OPTION as BAD_OPTION, GEN_LIMIT as LIMIT, GEN_RANGE as RANGE,
        GEN_UNSUPPORTED as UNSUPPORTED,
    };
}

/// A `fixed` crate type such as `I16F16`: signedness, integer and fractional bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FixedType {
    /// `I…` (true) or `U…`.
    pub signed: bool,
    /// Integer bits (including the sign bit for signed types).
    pub int_bits: u32,
    /// Fractional bits.
    pub frac_bits: u32,
}

impl Default for FixedType {
    fn default() -> Self {
        Self {
            signed: true,
            int_bits: 16,
            frac_bits: 16,
        }
    }
}

impl FixedType {
    /// Parses a `fixed` type alias (`I16F16`, `U8F8`, `I32F32` …); total width 8, 16, 32 or
    /// (signed only) 64 bits.
    pub fn parse(name: &str) -> Result<Self, String> {
        let bad = || {
            format!(
                "`{name}` is not a supported fixed type: expected I<int>F<frac> or U<int>F<frac> \
                 with 8, 16, 32 or (signed) 64 bits in all, e.g. I16F16"
            )
        };
        let signed = match name.as_bytes().first() {
            Some(b'I') => true,
            Some(b'U') => false,
            _ => return Err(bad()),
        };
        let (i, f) = name[1..].split_once('F').ok_or_else(bad)?;
        let int_bits: u32 = i.parse().map_err(|_| bad())?;
        let frac_bits: u32 = f.parse().map_err(|_| bad())?;
        let total = int_bits + frac_bits;
        if !(matches!(total, 8 | 16 | 32) || (signed && total == 64)) {
            return Err(bad());
        }
        if int_bits == 0 && signed {
            return Err(bad());
        }
        Ok(Self {
            signed,
            int_bits,
            frac_bits,
        })
    }

    /// The alias name, e.g. `I16F16`.
    pub fn name(&self) -> String {
        format!(
            "{}{}F{}",
            if self.signed { 'I' } else { 'U' },
            self.int_bits,
            self.frac_bits
        )
    }

    /// Total width in bits.
    pub fn bits(&self) -> u32 {
        self.int_bits + self.frac_bits
    }

    /// The primitive holding the raw bits, e.g. `i32`.
    pub fn raw_type(&self) -> String {
        format!("{}{}", if self.signed { 'i' } else { 'u' }, self.bits())
    }

    /// Smallest raw value.
    pub fn min_raw(&self) -> i64 {
        if self.signed {
            i64::MIN >> (64 - self.bits())
        } else {
            0
        }
    }

    /// Largest raw value.
    pub fn max_raw(&self) -> i64 {
        if self.signed {
            i64::MAX >> (64 - self.bits())
        } else {
            ((1u64 << self.bits()) - 1) as i64
        }
    }

    /// One raw unit in real terms.
    pub fn lsb(&self) -> f64 {
        (-(self.frac_bits as f64)).exp2()
    }

    /// `x` rounded to the nearest raw value, saturated (NaN gives 0).
    pub fn to_raw(&self, x: f64) -> i64 {
        if x.is_nan() {
            return 0;
        }
        let r = (x * (self.frac_bits as f64).exp2()).round();
        if r <= self.min_raw() as f64 {
            self.min_raw()
        } else if r >= self.max_raw() as f64 {
            self.max_raw()
        } else {
            r as i64
        }
    }

    /// The real value of raw bits.
    pub fn from_raw(&self, raw: i64) -> f64 {
        raw as f64 * self.lsb()
    }

    /// True when `x` is inside the representable range.
    pub fn fits(&self, x: f64) -> bool {
        let s = (self.frac_bits as f64).exp2();
        x * s >= self.min_raw() as f64 && x * s <= self.max_raw() as f64
    }
}

/// `Err` with what a resolution must be when the generated code cannot sample `n` points: the
/// general [`crate::ir::RESOLUTION_LIMITS`], and at most [`rt::MAX_SAMPLES`] (the runtime's
/// sample buffer and its `u16` counts).
pub fn check_resolution(n: u32) -> Result<u32, String> {
    ir::check_resolution(n)?;
    if n > u32::from(rt::MAX_SAMPLES) {
        return Err(format!(
            "the generated code samples at most {} points, found resolution {n}",
            rt::MAX_SAMPLES
        ));
    }
    Ok(n)
}

/// Options of the fixed-point back end (shared by `fuzzy!`, `fuzzyc gen` and `FixedEngine`).
#[derive(Debug, Clone, PartialEq)]
pub struct GenOptions {
    /// Samples of the output universe for integral defuzzifiers; `None`: the file's
    /// `OPTION RESOLUTION`, else the default ([`resolution`]).
    pub resolution: Option<u32>,
    /// The `fixed` type of inputs and outputs.
    pub fixed: FixedType,
    /// Which `FUNCTION_BLOCK` (by name) when a file has several; `None`: all of them.
    pub block: Option<String>,
    /// Path under which generated code finds the runtime crate.
    pub runtime_path: String,
    /// The semantics profile the block is read under; the tables compute what the interpreter
    /// computes under it, or the build says what they cannot. `None`: the module's dialect's
    /// profile where a module is compiled ([`super::rust::generate`]), else `iec`.
    pub semantics: Option<Semantics>,
}

impl Default for GenOptions {
    fn default() -> Self {
        Self {
            resolution: None,
            fixed: FixedType::default(),
            block: None,
            runtime_path: "::fuzzy_runtime".to_owned(),
            semantics: None,
        }
    }
}

/// Owned fuzzification table of one input (see [`rt::Input`]).
#[derive(Debug, Clone, PartialEq)]
pub struct InputTables {
    /// Interval boundaries.
    pub breaks: Vec<i64>,
    /// Per interval anchor.
    pub anchors: Vec<i64>,
    /// Slots per interval.
    pub width: u8,
    /// Slope shift.
    pub shift: u8,
    /// Slot terms.
    pub slot_term: Vec<u8>,
    /// Slot local term indices.
    pub slot_local: Vec<u8>,
    /// Slot μ at the anchor.
    pub slot_mu: Vec<Mu>,
    /// Slot slopes.
    pub slot_slope: Vec<i64>,
    /// Slots need the `0..=ONE` clamp (not proven inside by the builder).
    pub clamp: bool,
}

/// Owned rule table (see [`rt::Table`]).
#[derive(Debug, Clone, PartialEq)]
pub struct TableTables {
    /// Row input.
    pub row: u8,
    /// Column input.
    pub col: u8,
    /// Columns.
    pub cols: u8,
    /// Cells (consequents, or output terms when `direct`).
    pub cells: Vec<u8>,
    /// Cells are output terms concluded with weight 1.
    pub direct: bool,
    /// With `direct`: accumulation by sum.
    pub sum: bool,
}

/// Owned rule block (see [`rt::Block`]).
#[derive(Debug, Clone, PartialEq)]
pub struct BlockTables {
    /// AND code.
    pub and: u8,
    /// OR code.
    pub or: u8,
    /// Dense tables.
    pub tables: Vec<TableTables>,
    /// The program of the other rules.
    pub program: Vec<u8>,
}

/// Owned output defuzzification (see [`rt::Output`]).
#[derive(Debug, Clone, PartialEq)]
pub struct OutputTables {
    /// Method code.
    pub method: u8,
    /// ACT code.
    pub act: u8,
    /// ACCU code.
    pub accu: u8,
    /// Raw min.
    pub min: i64,
    /// Raw span.
    pub span: u64,
    /// Samples.
    pub samples: u16,
    /// The output's terms.
    pub terms: Vec<u8>,
    /// First sample of each term's support.
    pub starts: Vec<u16>,
    /// Where each term's samples begin in `mu` (one more entry than `terms`).
    pub offsets: Vec<u16>,
    /// μ at the samples of each support.
    pub mu: Vec<Mu>,
    /// COGS terms.
    pub cogs_term: Vec<u8>,
    /// COGS positions (Q20); `TB_SOM`/`TB_LOM`: per sample, the rank of its magnitude.
    pub cogs_pos: Vec<u32>,
    /// `LIN_*`: per term, one Q32 coefficient per input.
    pub lin_coef: Vec<i64>,
    /// `LIN_*`: per term, the constant in raw units × 2^16.
    pub lin_const: Vec<i64>,
    /// `LIN_*`: the raw range results saturate into.
    pub sat_min: i64,
    /// `LIN_*`: see `sat_min`.
    pub sat_max: i64,
    /// Raw default.
    pub default: i64,
    /// NC.
    pub hold: bool,
    /// Initial value of the `NC` state (raw).
    pub initial: i64,
}

/// Everything [`fuzzy_runtime::Model`] borrows, owned; built once by [`build`].
#[derive(Debug, Clone, PartialEq)]
pub struct Tables {
    /// Inputs in declaration order (their IR handles in `input_vars`).
    pub inputs: Vec<InputTables>,
    /// Rule blocks.
    pub blocks: Vec<BlockTables>,
    /// Outputs in declaration order (their IR handles in `output_vars`).
    pub outputs: Vec<OutputTables>,
    /// Consequent terms.
    pub cons_term: Vec<u8>,
    /// Consequent weights.
    pub cons_weight: Vec<Mu>,
    /// Consequent accumulates by sum.
    pub cons_sum: Vec<bool>,
    /// Some rule reads an output term's degree.
    pub reads_outputs: bool,
    /// Number of terms (length of the degree scratch).
    pub n_terms: usize,
    /// The input variables, in the order of `inputs`.
    pub input_vars: Vec<Handle<Variable>>,
    /// The output variables, in the order of `outputs`.
    pub output_vars: Vec<Handle<Variable>>,
    /// The resolution used.
    pub resolution: u32,
    /// The fixed type.
    pub fixed: FixedType,
}

impl Tables {
    /// The runtime view of the tables.
    pub fn with_model<R>(&self, f: impl FnOnce(&rt::Model<'_>) -> R) -> R {
        let inputs: Vec<rt::Input<'_>> = self
            .inputs
            .iter()
            .map(|i| rt::Input {
                breaks: &i.breaks,
                anchors: &i.anchors,
                width: i.width,
                shift: i.shift,
                slot_term: &i.slot_term,
                slot_local: &i.slot_local,
                slot_mu: &i.slot_mu,
                slot_slope: &i.slot_slope,
                clamp: i.clamp,
            })
            .collect();
        let tables: Vec<Vec<rt::Table<'_>>> = self
            .blocks
            .iter()
            .map(|b| {
                b.tables
                    .iter()
                    .map(|t| rt::Table {
                        row: t.row,
                        col: t.col,
                        cols: t.cols,
                        cells: &t.cells,
                        direct: t.direct,
                        sum: t.sum,
                    })
                    .collect()
            })
            .collect();
        let blocks: Vec<rt::Block<'_>> = self
            .blocks
            .iter()
            .zip(&tables)
            .map(|(b, t)| rt::Block {
                and: b.and,
                or: b.or,
                tables: t,
                program: &b.program,
            })
            .collect();
        let outputs: Vec<rt::Output<'_>> = self
            .outputs
            .iter()
            .map(|o| rt::Output {
                method: o.method,
                act: o.act,
                accu: o.accu,
                min: o.min,
                span: o.span,
                samples: o.samples,
                terms: &o.terms,
                starts: &o.starts,
                offsets: &o.offsets,
                mu: &o.mu,
                cogs_term: &o.cogs_term,
                cogs_pos: &o.cogs_pos,
                lin_coef: &o.lin_coef,
                lin_const: &o.lin_const,
                sat_min: o.sat_min,
                sat_max: o.sat_max,
                default: o.default,
                hold: o.hold,
            })
            .collect();
        let model = rt::Model {
            inputs: &inputs,
            blocks: &blocks,
            outputs: &outputs,
            cons_term: &self.cons_term,
            cons_weight: &self.cons_weight,
            cons_sum: &self.cons_sum,
            reads_outputs: self.reads_outputs,
        };
        f(&model)
    }

    /// The largest number of samples of an output (length of the aggregation scratch, ≥ 1).
    pub fn max_samples(&self) -> usize {
        self.outputs
            .iter()
            .map(|o| usize::from(o.samples))
            .max()
            .unwrap_or(0)
            .max(1)
    }

    /// Bytes of table data (what the generated `static`s occupy).
    pub fn table_bytes(&self) -> usize {
        let inputs: usize = self
            .inputs
            .iter()
            .map(|i| {
                8 * (i.breaks.len() + i.anchors.len() + i.slot_slope.len())
                    + i.slot_term.len()
                    + i.slot_local.len()
                    + 2 * i.slot_mu.len()
            })
            .sum();
        let blocks: usize = self
            .blocks
            .iter()
            .map(|b| b.program.len() + b.tables.iter().map(|t| t.cells.len()).sum::<usize>())
            .sum();
        let outputs: usize = self
            .outputs
            .iter()
            .map(|o| {
                o.terms.len()
                    + 2 * (o.starts.len() + o.offsets.len())
                    + 4 * o.mu.len()
                    + o.cogs_term.len()
                    + 4 * o.cogs_pos.len()
                    + 8 * (o.lin_coef.len() + o.lin_const.len())
            })
            .sum();
        inputs + blocks + outputs + 4 * self.cons_term.len()
    }
}

/// Collects diagnostics with the spans of one block, when known.
struct Ctx<'a> {
    spans: Option<&'a SpanTable>,
    diags: Vec<Diagnostic>,
}

impl Ctx<'_> {
    fn term_span(&self, t: Handle<Term>) -> Span {
        self.spans
            .and_then(|s| s.terms.get(t.index()).copied())
            .unwrap_or_default()
    }
    fn var_span(&self, v: Handle<Variable>) -> Span {
        self.spans
            .and_then(|s| s.variables.get(v.index()).copied())
            .unwrap_or_default()
    }
    fn rule_span(&self, b: usize, r: usize) -> Span {
        self.spans
            .and_then(|s| s.rules.get(b).and_then(|rs| rs.get(r)).copied())
            .or_else(|| self.spans.and_then(|s| s.rule_blocks.get(b).copied()))
            .unwrap_or_default()
    }
    fn block_span(&self, b: usize) -> Span {
        self.spans
            .and_then(|s| s.rule_blocks.get(b).copied())
            .unwrap_or_default()
    }
    fn unsupported(&mut self, what: String, span: Span) {
        self.diags.push(
            Diagnostic::error(
                codes::UNSUPPORTED,
                format!("the fixed-point code generator does not support {what}"),
                span,
            )
            .with_label("not supported in generated code")
            .with_help(
                "use the f64 interpreter (`fuzzyc eval`) for this file, or rewrite it with \
                 tabulable shapes and IEC operators",
            ),
        );
    }
}

/// Builds the tables of `block`. `spans` (from the front end) place the diagnostics.
pub fn build(
    block: &FunctionBlock,
    spans: Option<&SpanTable>,
    options: &GenOptions,
) -> Result<Tables, Vec<Diagnostic>> {
    let mut cx = Ctx {
        spans,
        diags: Vec::new(),
    };
    let fx = options.fixed;
    let (resolved, errors) = resolve::resolve_all(
        block,
        &resolve::Options {
            semantics: options.semantics.unwrap_or_default(),
            resolution: options.resolution,
        },
    );
    cx.diags
        .extend(errors.iter().map(|e| e.to_diagnostic(spans)));
    let Some(resolution) = buildable(&mut cx, block, &resolved) else {
        return Err(cx.diags);
    };
    let input_vars: Vec<Handle<Variable>> = block.inputs().map(|(h, _)| h).collect();
    let output_vars: Vec<Handle<Variable>> = block.outputs().map(|(h, _)| h).collect();
    let inputs: Vec<InputTables> = input_vars
        .iter()
        .filter_map(|&v| build_input(&mut cx, block, v, fx, resolved.semantics))
        .collect();
    let mut rules = Rules {
        complement_of: block.complement_terms(),
        ..Rules::default()
    };
    let n_terms = block.terms.len() + rules.complement_of.iter().flatten().count();
    if n_terms >= usize::from(NONE) {
        cx.diags.push(Diagnostic::error(
            codes::LIMIT,
            format!(
                "function block `{}` has {n_terms} terms with the complements its negated \
                 conclusions need; generated code supports at most {}",
                block.name,
                NONE - 1
            ),
            cx.spans.map(|s| s.block).unwrap_or_default(),
        ));
        return Err(cx.diags);
    }
    let mut blocks = Vec::new();
    for (bi, (_, rb)) in block.rule_blocks.iter().enumerate() {
        if rb.enabled {
            blocks.push(rules.block(&mut cx, block, &resolved, bi, rb, &input_vars)?);
        }
    }
    let outputs: Vec<OutputTables> = output_vars
        .iter()
        .filter_map(|&v| {
            let (act, accu, bi) =
                rules
                    .out_ops
                    .get(&v)
                    .copied()
                    .unwrap_or((tnorm::MIN, snorm::MAX, 0));
            rules.check_sum_of_min(&mut cx, block, &resolved, v, (act, accu, bi));
            let out = resolved.output(v)?;
            build_output(
                &mut cx,
                block,
                out,
                resolved.semantics,
                fx,
                resolution,
                act,
                accu,
                &rules.rules_per_term,
                &rules.complement_of,
            )
        })
        .collect();
    if cx.diags.iter().any(Diagnostic::is_error) {
        return Err(cx.diags);
    }
    let cons = &rules.cons;
    let cons_sum: Vec<bool> = cons
        .iter()
        .map(|(_, _, v)| rules.out_ops.get(v).is_some_and(|o| o.1 != snorm::MAX))
        .collect();
    store_direct(&mut blocks, cons, &cons_sum);
    Ok(Tables {
        inputs,
        blocks,
        outputs,
        cons_term: cons.iter().map(|c| c.0.index() as u8).collect(),
        cons_weight: cons.iter().map(|c| c.1).collect(),
        cons_sum,
        reads_outputs: rules.any_reads_outputs,
        n_terms,
        input_vars,
        output_vars,
        resolution,
        fixed: fx,
    })
}

/// The resolution to build at, or `None` when the block cannot be built at all (the profile,
/// the resolution or the number of terms; the reason is in `cx`).
fn buildable(cx: &mut Ctx<'_>, block: &FunctionBlock, resolved: &Resolved) -> Option<u32> {
    if resolved.semantics == Semantics::Jfuzzylogic {
        cx.unsupported(
            "the jfuzzylogic semantics profile (its samples start at the range's minimum and \
             its defaults differ); read the file as IEC (`--dialect iec`)"
                .to_owned(),
            cx.spans.map(|s| s.block).unwrap_or_default(),
        );
        return None;
    }
    if resolved
        .resolution
        .is_some_and(|n| ir::check_resolution(n).is_err())
    {
        // Resolve has said so.
        return None;
    }
    // What only an `.fll` can say: fuzzylite's activation methods and an output's own
    // resolution (the generated code samples every output at one resolution).
    let mut refused = false;
    for (bh, rb) in block.rule_blocks.iter() {
        if !rb.activation.is_general() {
            cx.unsupported(
                format!(
                    "fuzzylite's `{:?}` activation of rule block {} (the generated code fires \
                     every rule, as `General` does)",
                    rb.activation,
                    rb.name
                        .clone()
                        .unwrap_or_else(|| format!("{}", bh.index() + 1))
                ),
                cx.spans
                    .and_then(|s| s.rule_blocks.get(bh.index()).copied())
                    .unwrap_or_default(),
            );
            refused = true;
        }
    }
    for out in &resolved.outputs {
        if let Some(n) = out.resolution {
            cx.unsupported(
                format!(
                    "output `{}` has its own resolution {n} (the generated code samples every \
                     output at one resolution; pass `--resolution`)",
                    block.variables[out.var].name
                ),
                cx.spans
                    .and_then(|s| s.variables.get(out.var.index()).copied())
                    .unwrap_or_default(),
            );
            refused = true;
        }
    }
    if refused {
        return None;
    }
    let resolution = resolution(resolved);
    if let Err(message) = check_resolution(resolution) {
        cx.diags.push(Diagnostic::error(
            codes::BAD_OPTION,
            message,
            cx.spans.map(|s| s.block).unwrap_or_default(),
        ));
        return None;
    }
    if block.terms.len() >= usize::from(NONE) {
        cx.diags.push(Diagnostic::error(
            codes::LIMIT,
            format!(
                "function block `{}` has {} terms; generated code supports at most {}",
                block.name,
                block.terms.len(),
                NONE - 1
            ),
            cx.spans.map(|s| s.block).unwrap_or_default(),
        ));
        return None;
    }
    Some(resolution)
}

/// The conclusions, rule tables and programs of the rule blocks, as they are compiled.
#[derive(Default)]
struct Rules {
    /// Per conclusion: its term, its weight and its output.
    cons: Vec<(Handle<Term>, Mu, Handle<Variable>)>,
    /// Per output: its ACT, its ACCU and the first rule block concluding it.
    out_ops: HashMap<Handle<Variable>, (u8, u8, usize)>,
    /// How many conclusions name each term.
    rules_per_term: HashMap<Handle<Term>, usize>,
    any_reads_outputs: bool,
    /// Per IR term: the term a negated conclusion on it concludes ([`FunctionBlock::complement_terms`]).
    complement_of: Vec<Option<Handle<Term>>>,
}

/// The terms of output `v` in the tables: its own, then the complements negated conclusions
/// name, with the IR term each samples and whether it is the complement.
fn table_terms(
    block: &FunctionBlock,
    v: Handle<Variable>,
    complement_of: &[Option<Handle<Term>>],
) -> Vec<(Handle<Term>, Handle<Term>, bool)> {
    let own = &block.variables[v].terms;
    own.iter()
        .map(|&t| (t, t, false))
        .chain(
            own.iter()
                .filter_map(|&t| complement_of[t.index()].map(|c| (c, t, true))),
        )
        .collect()
}

impl Rules {
    /// Compiles rule block `bi`: its operators, its two-input conjunctions into dense tables,
    /// every other rule into the program. `Err` when a limit of the tables is exceeded.
    fn block(
        &mut self,
        cx: &mut Ctx<'_>,
        block: &FunctionBlock,
        resolved: &Resolved,
        bi: usize,
        rb: &ir::RuleBlock,
        input_vars: &[Handle<Variable>],
    ) -> Result<BlockTables, Vec<Diagnostic>> {
        let (and, or, act) = operators(cx, &resolved.rule_blocks[bi], bi);
        let reads_outputs = rb.rules.iter().any(|r| reads_output(block, &r.antecedent));
        self.any_reads_outputs |= reads_outputs;
        let mut tables: Vec<(Handle<Variable>, Handle<Variable>, Vec<u8>)> = Vec::new();
        let mut program = Vec::new();
        for (ri, rule) in rb.rules.iter().enumerate() {
            let span = cx.rule_span(bi, ri);
            if toolbox_hedge(&rule.antecedent) {
                cx.unsupported(
                    "the toolbox's numeric hedges (MF index `k.3`, μ³) in a condition".to_owned(),
                    span,
                );
                continue;
            }
            let ids = self.conclusions(cx, block, resolved, bi, rule, act, reads_outputs, span);
            if self.cons.len() > usize::from(NONE) {
                cx.diags.push(Diagnostic::error(
                    codes::LIMIT,
                    format!(
                        "more than {} conclusions in function block `{}`",
                        NONE, block.name
                    ),
                    span,
                ));
                return Err(std::mem::take(&mut cx.diags));
            }
            if !reads_outputs && in_dense_table(block, rule, &ids, &mut tables) {
                continue;
            }
            if depth(&rule.antecedent) > rt::STACK {
                cx.diags.push(Diagnostic::error(
                    codes::LIMIT,
                    format!("this rule's condition nests deeper than {}", rt::STACK),
                    span,
                ));
                continue;
            }
            compile_antecedent(&rule.antecedent, &mut program);
            for id in ids {
                program.extend([op::FIRE, id as u8]);
            }
            program.push(op::POP);
        }
        let input_index =
            |v: Handle<Variable>| input_vars.iter().position(|&h| h == v).unwrap_or(0) as u8;
        Ok(BlockTables {
            and,
            or,
            tables: tables
                .into_iter()
                .map(|(va, vb, cells)| TableTables {
                    row: input_index(va),
                    col: input_index(vb),
                    cols: block.variables[vb].terms.len() as u8,
                    cells,
                    direct: false,
                    sum: false,
                })
                .collect(),
            program,
        })
    }

    /// Adds `rule`'s conclusions, with the ACCU resolve gives each; their indices.
    #[allow(clippy::too_many_arguments)]
    fn conclusions(
        &mut self,
        cx: &mut Ctx<'_>,
        block: &FunctionBlock,
        resolved: &Resolved,
        bi: usize,
        rule: &ir::Rule,
        act: u8,
        reads_outputs: bool,
        span: Span,
    ) -> Vec<usize> {
        let (cons, out_ops, rules_per_term) =
            (&mut self.cons, &mut self.out_ops, &mut self.rules_per_term);
        let complement_of = &self.complement_of;
        let mut ids = Vec::new();
        for (ci, c) in rule.consequents.iter().enumerate() {
            let var = &block.variables[c.var];
            // Resolve has refused conclusions on inputs.
            let Some(o) = resolved.output_of_var[c.var.index()] else {
                continue;
            };
            if !c.hedges.is_empty() {
                cx.unsupported("hedges in a conclusion".to_owned(), span);
            }
            // A negated conclusion concludes the complement's own term (`complement_terms`).
            let term = match complement_of.get(c.term.index()).copied().flatten() {
                Some(t) if c.complement => t,
                _ => c.term,
            };
            let weight = resolved.weight(rule, ci);
            if !(0.0..=1.0).contains(&weight) {
                cx.unsupported(format!("the rule weight WITH {weight}"), span);
            }
            let weighted = matches!(resolved.outputs[o].method, Method::Weighted { .. });
            let toolbox = resolved.semantics.is_toolbox();
            let accu = match resolved.accu(bi, o) {
                SNorm::Max => snorm::MAX,
                SNorm::BoundedSum => snorm::BSUM,
                SNorm::NormalizedSum => snorm::NSUM,
                // A weighted output adds its terms' degrees as they are.
                SNorm::Sum if weighted && !reads_outputs => snorm::SUM,
                // The toolbox's `sum` and `probor` aggregations of an integral output, sample
                // by sample (`check_sum_of_min` refuses what that cannot compute).
                SNorm::Sum if toolbox && !reads_outputs => snorm::SUM,
                SNorm::ProbSum if toolbox && !weighted && !reads_outputs => snorm::ASUM,
                other => {
                    cx.unsupported(format!("ACCU : {other:?}"), cx.block_span(bi));
                    snorm::MAX
                }
            };
            let entry = out_ops.entry(c.var).or_insert((act, accu, bi));
            if (entry.0, entry.1) != (act, accu) {
                cx.unsupported(
                    format!(
                        "output `{}` concluded by rule blocks with different ACT/ACCU",
                        var.name
                    ),
                    cx.block_span(bi),
                );
            }
            *rules_per_term.entry(term).or_default() += 1;
            let w = (weight.clamp(0.0, 1.0) * f64::from(ONE)).round() as Mu;
            ids.push(cons.len());
            cons.push((term, w, c.var));
        }
        ids
    }

    /// ACCU : BSUM/NSUM over ACT : MIN sums an integral output's clipped terms sample by
    /// sample, which the tables cannot when one term is concluded by several rules; a SUM
    /// adds at most 255 conclusions per term before its accumulator saturates.
    fn check_sum_of_min(
        &self,
        cx: &mut Ctx<'_>,
        block: &FunctionBlock,
        resolved: &Resolved,
        v: Handle<Variable>,
        (act, accu, bi): (u8, u8, usize),
    ) {
        let concluding = |t: &Handle<Term>| self.rules_per_term.get(t).copied().unwrap_or(0);
        let terms: Vec<Handle<Term>> = table_terms(block, v, &self.complement_of)
            .into_iter()
            .map(|(t, _, _)| t)
            .collect();
        if accu == snorm::SUM && terms.iter().any(|t| concluding(t) > 255) {
            cx.unsupported(
                format!(
                    "ACCU : SUM over more than 255 conclusions on one term of `{}`",
                    block.variables[v].name
                ),
                cx.block_span(bi),
            );
        }
        let integral = resolved
            .output(v)
            .is_some_and(|o| matches!(o.method, Method::Integral(_)));
        // `probor` combines each rule's clipped or scaled term sample by sample: one rule per
        // term is what the tables can do, whatever the ACT.
        if integral && accu == snorm::ASUM && terms.iter().any(|t| concluding(t) > 1) {
            cx.unsupported(
                format!(
                    "AggMethod probor (ACCU : ASUM) when a term of `{}` is concluded by several rules",
                    block.variables[v].name
                ),
                cx.block_span(bi),
            );
            return;
        }
        if integral
            && accu != snorm::MAX
            && act == tnorm::MIN
            && terms.iter().any(|t| concluding(t) > 1)
        {
            cx.unsupported(
                format!(
                    "ACCU : {} with ACT : MIN when a term of `{}` is concluded by several rules",
                    if accu == snorm::SUM {
                        "SUM"
                    } else {
                        "BSUM/NSUM"
                    },
                    block.variables[v].name
                ),
                cx.block_span(bi),
            );
        }
    }
}

/// A rule block's AND, OR and ACT as the runtime's operator codes.
fn operators(cx: &mut Ctx<'_>, ops: &resolve::RuleBlock, bi: usize) -> (u8, u8, u8) {
    let and = match ops.and {
        TNorm::Min => tnorm::MIN,
        TNorm::Prod => tnorm::PROD,
        TNorm::BoundedDiff => tnorm::BDIF,
        other => {
            cx.unsupported(format!("AND : {other:?}"), cx.block_span(bi));
            tnorm::MIN
        }
    };
    let or = match ops.or {
        SNorm::Max => snorm::MAX,
        SNorm::ProbSum => snorm::ASUM,
        SNorm::BoundedSum => snorm::BSUM,
        SNorm::NormalizedSum => snorm::NSUM,
        other => {
            cx.unsupported(format!("OR : {other:?}"), cx.block_span(bi));
            snorm::MAX
        }
    };
    let act = match ops.act {
        TNorm::Min => tnorm::MIN,
        TNorm::Prod => tnorm::PROD,
        other => {
            cx.unsupported(format!("ACT : {other:?}"), cx.block_span(bi));
            tnorm::MIN
        }
    };
    (and, or, act)
}

/// Puts a two-input conjunction with one conclusion into the dense table of its two inputs,
/// unless its cell is taken; whether it did.
fn in_dense_table(
    block: &FunctionBlock,
    rule: &ir::Rule,
    ids: &[usize],
    tables: &mut Vec<(Handle<Variable>, Handle<Variable>, Vec<u8>)>,
) -> bool {
    if let ([id], Antecedent::And { lhs, rhs }) = (ids, &rule.antecedent)
        && let (
            Antecedent::Is {
                var: va,
                term: ta,
                hedges: ha,
            },
            Antecedent::Is {
                var: vb,
                term: tb,
                hedges: hb,
            },
        ) = (&**lhs, &**rhs)
        && ha.is_empty()
        && hb.is_empty()
        && va != vb
        && block.variables[*va].kind == VarKind::Input
        && block.variables[*vb].kind == VarKind::Input
    {
        let (va, vb) = (*va, *vb);
        let la = local(block, va, *ta);
        let lb = local(block, vb, *tb);
        let cols = block.variables[vb].terms.len();
        let rows = block.variables[va].terms.len();
        let idx = match tables.iter().position(|t| t.0 == va && t.1 == vb) {
            Some(i) => i,
            None => {
                tables.push((va, vb, vec![NONE; rows * cols]));
                tables.len() - 1
            }
        };
        let cell = &mut tables[idx].2[la * cols + lb];
        if *cell == NONE {
            *cell = *id as u8;
            return true;
        }
    }
    false
}

/// A table whose consequents all have weight 1 and one accumulation stores the output terms
/// directly.
fn store_direct(
    blocks: &mut [BlockTables],
    cons: &[(Handle<Term>, Mu, Handle<Variable>)],
    cons_sum: &[bool],
) {
    for table in blocks.iter_mut().flat_map(|b| b.tables.iter_mut()) {
        let used: Vec<usize> = table
            .cells
            .iter()
            .filter(|&&c| c != NONE)
            .map(|&c| usize::from(c))
            .collect();
        let Some(&first) = used.first() else {
            continue;
        };
        if used
            .iter()
            .all(|&c| cons[c].1 == ONE && cons_sum[c] == cons_sum[first])
        {
            for c in table.cells.iter_mut().filter(|c| **c != NONE) {
                *c = cons[usize::from(*c)].0.index() as u8;
            }
            table.direct = true;
            table.sum = cons_sum[first];
        }
    }
}

fn local(block: &FunctionBlock, v: Handle<Variable>, t: Handle<Term>) -> usize {
    block.variables[v]
        .terms
        .iter()
        .position(|&x| x == t)
        .unwrap_or(0)
}

fn reads_output(block: &FunctionBlock, a: &Antecedent) -> bool {
    match a {
        Antecedent::Is { var, .. } => block.variables[*var].kind == VarKind::Output,
        Antecedent::Not { arg } => reads_output(block, arg),
        Antecedent::And { lhs, rhs } | Antecedent::Or { lhs, rhs } => {
            reads_output(block, lhs) || reads_output(block, rhs)
        }
    }
}

fn depth(a: &Antecedent) -> usize {
    match a {
        Antecedent::Is { .. } => 1,
        Antecedent::Not { arg } => depth(arg),
        Antecedent::And { lhs, rhs } | Antecedent::Or { lhs, rhs } => {
            depth(lhs).max(1 + depth(rhs))
        }
    }
}

/// Whether a condition uses a hedge of [`Hedge::is_toolbox`].
fn toolbox_hedge(a: &Antecedent) -> bool {
    match a {
        Antecedent::Is { hedges, .. } => hedges.iter().any(|h| h.is_toolbox()),
        Antecedent::Not { arg } => toolbox_hedge(arg),
        Antecedent::And { lhs, rhs } | Antecedent::Or { lhs, rhs } => {
            toolbox_hedge(lhs) || toolbox_hedge(rhs)
        }
    }
}

fn compile_antecedent(a: &Antecedent, program: &mut Vec<u8>) {
    match a {
        Antecedent::Is { term, hedges, .. } => {
            program.extend([op::LOAD, term.index() as u8]);
            for h in hedges.iter().rev() {
                let code = match h {
                    Hedge::Not => hedge::NOT,
                    Hedge::Very => hedge::VERY,
                    Hedge::Somewhat => hedge::SOMEWHAT,
                    Hedge::Extremely => hedge::EXTREMELY,
                    Hedge::Seldom => hedge::SELDOM,
                    Hedge::Any => hedge::ANY,
                    // Refused before any rule is compiled (`toolbox_hedge`).
                    Hedge::Power(_) | Hedge::Root(_) => continue,
                };
                program.extend([op::HEDGE, code]);
            }
        }
        Antecedent::Not { arg } => {
            compile_antecedent(arg, program);
            program.extend([op::HEDGE, hedge::NOT]);
        }
        Antecedent::And { lhs, rhs } | Antecedent::Or { lhs, rhs } => {
            compile_antecedent(lhs, program);
            compile_antecedent(rhs, program);
            program.push(if matches!(a, Antecedent::And { .. }) {
                op::AND
            } else {
                op::OR
            });
        }
    }
}

/// μ tolerance of the piecewise-linear approximation of smooth input shapes.
const SMOOTH_TOLERANCE: f64 = 1.0 / 8192.0;

/// A term as breakpoints `(x, μ)` (height applied), constant beyond both ends.
fn term_pwl(
    cx: &mut Ctx<'_>,
    block: &FunctionBlock,
    t: Handle<Term>,
    domain: Option<(f64, f64)>,
    outer: Option<(f64, f64)>,
    semantics: Semantics,
) -> Option<Vec<(f64, f64)>> {
    let term = &block.terms[t];
    let span = cx.term_span(t);
    if !(0.0..=1.0).contains(&term.height) {
        cx.unsupported(
            format!("the term height {} (outside [0, 1])", term.height),
            span,
        );
        return None;
    }
    let scaled =
        |pts: Vec<(f64, f64)>| pts.into_iter().map(|(x, m)| (x, m * term.height)).collect();
    if let Some(pts) = shapes::breakpoints(&term.shape) {
        return Some(scaled(pts));
    }
    if matches!(
        term.shape,
        Shape::Singleton { .. } | Shape::Singletons { .. }
    ) {
        cx.unsupported(
            format!("the singleton term `{}` on an input variable", term.name),
            span,
        );
        return None;
    }
    if shapes::membership(&term.shape, 0.0, semantics).is_none() {
        cx.unsupported(
            format!("the {} term `{}`", shapes::name(&term.shape), term.name),
            span,
        );
        return None;
    }
    let Some((lo, hi)) = domain else {
        cx.unsupported(
            format!(
                "the smooth {} term `{}` on an input without RANGE",
                shapes::name(&term.shape),
                term.name
            ),
            span,
        );
        return None;
    };
    let f = |x: f64| shapes::membership(&term.shape, x, semantics).unwrap_or(0.0) * term.height;
    let inner = smooth_pwl(&f, lo, hi);
    // Beyond the range (toolbox profiles: inputs are not clamped), each side on its own.
    let Some((olo, ohi)) = outer else {
        return Some(inner);
    };
    let mut pts = Vec::new();
    if olo < lo {
        let left = smooth_pwl(&f, olo, lo);
        pts.extend_from_slice(&left[..left.len() - 1]);
    }
    pts.extend_from_slice(&inner);
    if ohi > hi {
        pts.extend_from_slice(&smooth_pwl(&f, hi, ohi)[1..]);
    }
    Some(pts)
}

/// Breakpoints of `f` on `[lo, hi]`, chords within [`SMOOTH_TOLERANCE`]: uniform refinement
/// until the chords are within tolerance, then greedy simplification.
fn smooth_pwl(f: &dyn Fn(f64) -> f64, lo: f64, hi: f64) -> Vec<(f64, f64)> {
    let mut n = 32usize;
    let pts = loop {
        let pts: Vec<(f64, f64)> = (0..=n)
            .map(|i| {
                let x = lo + (hi - lo) * i as f64 / n as f64;
                (x, f(x))
            })
            .collect();
        let worst = pts
            .windows(2)
            .map(|w| {
                let xm = 0.5 * (w[0].0 + w[1].0);
                (f(xm) - 0.5 * (w[0].1 + w[1].1)).abs()
            })
            .fold(0.0, f64::max);
        if worst <= SMOOTH_TOLERANCE || n >= 4096 {
            break pts;
        }
        n *= 2;
    };
    let mut kept = vec![pts[0]];
    let mut i = 0;
    while i + 1 < pts.len() {
        let mut j = i + 1;
        while j + 1 < pts.len() {
            let (a, b) = (pts[i], pts[j + 1]);
            let ok = pts[i + 1..=j].iter().all(|p| {
                let y = a.1 + (b.1 - a.1) * (p.0 - a.0) / (b.0 - a.0);
                (y - p.1).abs() <= SMOOTH_TOLERANCE
            });
            if !ok {
                break;
            }
            j += 1;
        }
        kept.push(pts[j]);
        i = j;
    }
    kept
}

/// Value of a raw-domain polyline just right of (`right`) or just left of `x`.
fn eval_side(pts: &[(i64, f64)], x: i64, right: bool) -> f64 {
    let (Some(first), Some(last)) = (pts.first(), pts.last()) else {
        return 0.0;
    };
    if (right && x < first.0) || (!right && x <= first.0) {
        return first.1;
    }
    if (right && x >= last.0) || (!right && x > last.0) {
        return last.1;
    }
    let seg = if right {
        pts.windows(2)
            .rposition(|w| w[0].0 <= x && x < w[1].0)
            .unwrap_or(0)
    } else {
        pts.windows(2)
            .position(|w| w[0].0 < x && x <= w[1].0)
            .unwrap_or(0)
    };
    let (a, b) = (pts[seg], pts[seg + 1]);
    a.1 + (b.1 - a.1) * (x - a.0) as f64 / (b.0 - a.0) as f64
}

/// Slopes are dμ/dx in Q1.15 per raw unit, times 2^SLOPE_SHIFT.
const SLOPE_SHIFT: u8 = 32;

fn quantize(mu: f64) -> Mu {
    (mu.clamp(0.0, 1.0) * f64::from(ONE)).round() as Mu
}

fn build_input(
    cx: &mut Ctx<'_>,
    block: &FunctionBlock,
    v: Handle<Variable>,
    fx: FixedType,
    semantics: Semantics,
) -> Option<InputTables> {
    let var = &block.variables[v];
    let domain = var.range.map(|r| (r.min, r.max));
    // The toolbox profiles do not clamp inputs into the range: smooth shapes are tabulated
    // over four ranges' widths on either side (where a bump has decayed to nothing and a
    // sigmoid reached its asymptote), within what the fixed type holds, and held constant
    // beyond.
    let outer = match domain {
        Some((lo, hi)) if semantics.is_toolbox() => {
            let w = hi - lo;
            let (min, max) = (fx.from_raw(fx.min_raw()), fx.from_raw(fx.max_raw()));
            Some(((lo - 4.0 * w).max(min), (hi + 4.0 * w).min(max)))
        }
        _ => None,
    };
    let mut terms = Vec::new();
    for &t in &var.terms {
        let pts = term_pwl(cx, block, t, domain, outer, semantics)?;
        for &(x, _) in &pts {
            if !fx.fits(x) {
                cx.diags.push(
                    Diagnostic::error(
                        codes::RANGE,
                        format!(
                            "the breakpoint {x} of term `{}` does not fit {}",
                            block.terms[t].name,
                            fx.name()
                        ),
                        cx.term_span(t),
                    )
                    .with_help("choose a wider `fixed` type or rescale the variable"),
                );
                return None;
            }
        }
        let mut raw: Vec<(i64, f64)> = pts.iter().map(|&(x, m)| (fx.to_raw(x), m)).collect();
        // A vertical step is right-continuous in the tables; where the shape takes the left
        // value at the step itself (a triangle's peak at its right foot, `TRIAN 5 10 10` at
        // 10), the step moves one raw unit to the right.
        let term = &block.terms[t];
        for i in 1..raw.len() {
            if raw[i].0 == raw[i - 1].0 && raw[i].1 != raw[i - 1].1 {
                let x = fx.from_raw(raw[i].0);
                if let Some(at) = shapes::membership(&term.shape, x, semantics) {
                    let at = at * term.height;
                    if (at - raw[i - 1].1).abs() < (at - raw[i].1).abs() {
                        raw[i].0 = raw[i].0.saturating_add(1);
                    }
                }
            }
            if raw[i].0 < raw[i - 1].0 {
                raw[i].0 = raw[i - 1].0;
            }
        }
        terms.push(raw);
    }
    let mut breaks: Vec<i64> = terms.iter().flatten().map(|p| p.0).collect();
    breaks.sort_unstable();
    breaks.dedup();
    let intervals = breaks.len() + 1;
    let mut per_interval: Vec<Vec<(u8, u8, Mu, i64)>> = Vec::with_capacity(intervals);
    let mut anchors = Vec::with_capacity(intervals);
    for k in 0..intervals {
        let anchor = if k == 0 {
            breaks.first().copied().unwrap_or(0)
        } else {
            breaks[k - 1]
        };
        anchors.push(anchor);
        let next = breaks.get(k).copied();
        let mut slots = Vec::new();
        for (l, pts) in terms.iter().enumerate() {
            let t = var.terms[l];
            let (m0, slope) = match (k, next) {
                (0, _) => (eval_side(pts, anchor, false), 0),
                (_, None) => (eval_side(pts, anchor, true), 0),
                (_, Some(next)) => {
                    let m0 = eval_side(pts, anchor, true);
                    let m1 = eval_side(pts, next, false);
                    let q0 = f64::from(quantize(m0));
                    let per_raw = (f64::from(quantize(m1)) - q0) / (next - anchor) as f64;
                    (m0, (per_raw * f64::from(SLOPE_SHIFT).exp2()).round() as i64)
                }
            };
            let q = quantize(m0);
            let m1 = match (k, next) {
                (0, _) | (_, None) => q,
                (_, Some(next)) => quantize(eval_side(pts, next, false)),
            };
            if q > 0 || m1 > 0 {
                slots.push((t.index() as u8, l as u8, q, slope));
            }
        }
        per_interval.push(slots);
    }
    let width = per_interval.iter().map(Vec::len).max().unwrap_or(0);
    let mut it = InputTables {
        breaks,
        anchors,
        width: width as u8,
        shift: SLOPE_SHIFT,
        slot_term: Vec::new(),
        slot_local: Vec::new(),
        slot_mu: Vec::new(),
        slot_slope: Vec::new(),
        clamp: false,
    };
    for slots in per_interval {
        for s in 0..width {
            let (t, l, m, sl) = slots.get(s).copied().unwrap_or((NONE, NONE, 0, 0));
            it.slot_term.push(t);
            it.slot_local.push(l);
            it.slot_mu.push(m);
            it.slot_slope.push(sl);
        }
    }
    it.clamp = needs_clamp(&it);
    Some(it)
}

/// Whether some slot of `it` can leave `0..=ONE` on its interval. The interpolation is
/// monotone in `dx`, so μ at both ends of each interval bounds it inside.
pub fn needs_clamp(it: &InputTables) -> bool {
    let width = usize::from(it.width);
    (0..=it.breaks.len()).any(|k| {
        let len = match (k, it.breaks.get(k)) {
            (0, _) | (_, None) => 1,
            (_, Some(&next)) => next - it.anchors[k],
        };
        (k * width..(k + 1) * width).any(|s| {
            [0, len - 1].into_iter().any(|dx| {
                let v = rt::slot_value(it.slot_mu[s], it.slot_slope[s], u32::from(it.shift), dx);
                !(0..=i64::from(ONE)).contains(&v)
            })
        })
    })
}

/// What the fuzzylite profile computes for an output that the tables cannot: the NaN of an
/// output without `DEFAULT`, `LOCK : RANGE` clamping a value outside `RANGE`.
fn fuzzylite_output(
    cx: &mut Ctx<'_>,
    block: &FunctionBlock,
    out: &resolve::Output,
    span: Span,
) -> Option<()> {
    let var = &block.variables[out.var];
    if out.default == DefaultValue::Missing && !out.lock_previous {
        cx.unsupported(
            format!(
                "output `{}` without DEFAULT (the fuzzylite profile gives NaN when no rule fires)",
                var.name
            ),
            span,
        );
        return None;
    }
    let outside = |x: f64| var.range.is_some_and(|r| x < r.min || x > r.max);
    let singleton_outside = var.terms.iter().any(|t| {
        matches!(&block.terms[*t].shape, Shape::Singleton { x } if x.as_const().is_none_or(outside))
    });
    let default_outside = matches!(out.default, DefaultValue::Value(x) if outside(x));
    if out.lock_range && (singleton_outside || default_outside) {
        cx.unsupported(
            format!(
                "`LOCK : RANGE` on a value outside the RANGE of `{}`",
                var.name
            ),
            span,
        );
        return None;
    }
    Some(())
}

#[allow(clippy::too_many_arguments)]
fn build_output(
    cx: &mut Ctx<'_>,
    block: &FunctionBlock,
    out: &resolve::Output,
    semantics: Semantics,
    fx: FixedType,
    resolution: u32,
    act: u8,
    accu: u8,
    rules_per_term: &HashMap<Handle<Term>, usize>,
    complement_of: &[Option<Handle<Term>>],
) -> Option<OutputTables> {
    let v = out.var;
    let var = &block.variables[v];
    let span = cx.var_span(v);
    if var.defuzz.is_none() {
        cx.unsupported(format!("output `{}` without DEFUZZIFY", var.name), span);
        return None;
    }
    let toolbox = semantics.is_toolbox();
    let matlab = semantics == Semantics::Matlab;
    let method = match out.method {
        Method::Integral(DefuzzMethod::Cog) if matlab => method::TB_COG,
        Method::Integral(DefuzzMethod::Cog) if toolbox => method::TB_TRAPZ,
        Method::Integral(DefuzzMethod::Coa) if toolbox => method::TB_BISECTOR,
        Method::Integral(DefuzzMethod::Mm) if matlab => method::TB_MOM,
        Method::Integral(DefuzzMethod::Lm) if matlab => method::TB_SOM,
        Method::Integral(DefuzzMethod::Rm) if matlab => method::TB_LOM,
        Method::Integral(DefuzzMethod::Mm) if toolbox => method::TB_MOM | method::TB_ZERO_MAX,
        Method::Integral(DefuzzMethod::Lm) if toolbox => method::TB_LEFT | method::TB_ZERO_MAX,
        Method::Integral(DefuzzMethod::Rm) if toolbox => method::TB_RIGHT | method::TB_ZERO_MAX,
        Method::Weighted { sum: true } if toolbox => method::WTSUM,
        Method::Integral(DefuzzMethod::Cog) => method::COG,
        Method::Integral(DefuzzMethod::Coa) => method::COA,
        Method::Integral(DefuzzMethod::Lm) => method::LM,
        Method::Integral(DefuzzMethod::Rm) => method::RM,
        Method::Integral(DefuzzMethod::Mm) => method::MM,
        Method::Weighted { sum: false } => method::COGS,
        Method::Integral(other) => {
            cx.unsupported(format!("METHOD : {other:?} (output `{}`)", var.name), span);
            return None;
        }
        Method::Weighted { sum: true } => {
            cx.unsupported(format!("the weighted sum (output `{}`)", var.name), span);
            return None;
        }
    };
    let linear = var
        .terms
        .iter()
        .any(|&t| matches!(block.terms[t].shape, Shape::Linear { .. }));
    let method = match method {
        method::COGS if linear && toolbox => method::LIN_WTAVER,
        method::WTSUM if linear => method::LIN_WTSUM,
        m => m,
    };
    let weighted = matches!(
        method,
        method::COGS | method::WTSUM | method::LIN_WTAVER | method::LIN_WTSUM
    );
    // fis.c divides a Sugeno output by the firing strengths of every rule, those that leave it
    // out too, and gives 0, not the middle, when only they fired (the interpreter's
    // `weighted_matlab`); the runtime sums per output.
    let left_out = block
        .rule_blocks
        .iter()
        .filter(|(_, rb)| rb.enabled)
        .flat_map(|(_, rb)| &rb.rules)
        .any(|r| !r.consequents.is_empty() && r.consequents.iter().all(|c| c.var != v));
    if weighted && matlab && left_out {
        cx.unsupported(
            format!(
                "under the matlab profile, a rule that leaves the Sugeno output `{}` out (output \
                 index 0): fis.c divides its {} by the firing strengths of every rule and takes \
                 0 when only such rules fire",
                var.name,
                if method == method::COGS || method == method::LIN_WTAVER {
                    "wtaver"
                } else {
                    "wtsum"
                }
            ),
            span,
        );
        return None;
    }
    let (lo, hi) = if weighted {
        let mut xs = Vec::new();
        for &t in &var.terms {
            match &block.terms[t].shape {
                Shape::Singleton { x } if x.as_const().is_some() => {
                    xs.push(x.as_const().unwrap_or_default())
                }
                // A Sugeno `constant` term is a singleton at its value.
                Shape::Constant { value } if toolbox => xs.push(*value),
                // Evaluated from the inputs at run time (`method::LIN_*`).
                Shape::Linear { .. } if toolbox => {}
                other => {
                    cx.unsupported(
                        format!(
                            "the {} term `{}` under METHOD : COGS",
                            shapes::name(other),
                            block.terms[t].name
                        ),
                        cx.term_span(t),
                    );
                    return None;
                }
            }
        }
        let r = var.range;
        let lo = xs
            .iter()
            .copied()
            .chain(r.map(|r| r.min))
            .fold(f64::INFINITY, f64::min);
        let hi = xs
            .iter()
            .copied()
            .chain(r.map(|r| r.max))
            .fold(f64::NEG_INFINITY, f64::max);
        if lo.is_finite() && hi.is_finite() {
            (lo, hi)
        } else {
            (0.0, 0.0)
        }
    } else {
        match out.universe {
            Some((lo, hi)) if lo.is_finite() && hi.is_finite() => (lo, hi),
            _ => {
                // Under iec, resolve has reported it for a concluded output (E0605).
                if semantics != Semantics::Iec || !out.concluded {
                    cx.unsupported(
                        format!("integral METHOD without RANGE (output `{}`)", var.name),
                        span,
                    );
                }
                return None;
            }
        }
    };
    if semantics == Semantics::Fuzzylite {
        fuzzylite_output(cx, block, out, span)?;
    }
    if !fx.fits(lo) || !fx.fits(hi) {
        cx.diags.push(
            Diagnostic::error(
                codes::RANGE,
                format!(
                    "the range {lo} .. {hi} of output `{}` does not fit {}",
                    var.name,
                    fx.name()
                ),
                span,
            )
            .with_help("choose a wider `fixed` type or rescale the variable"),
        );
        return None;
    }
    let (min, max) = (fx.to_raw(lo), fx.to_raw(hi));
    let span_raw = max.abs_diff(min);
    let default = match out.default {
        DefaultValue::Value(x) if x.is_finite() => Some(fx.to_raw(x)),
        DefaultValue::Value(_) => {
            cx.unsupported(
                format!("a non-finite DEFAULT (output `{}`)", var.name),
                span,
            );
            return None;
        }
        // fis.c: the middle of the output's range when nothing fired (or the total is 0).
        DefaultValue::Nc | DefaultValue::Missing if matlab => match out.universe {
            Some((a, b)) if a.is_finite() && b.is_finite() && fx.fits(0.5 * (a + b)) => {
                Some(fx.to_raw(0.5 * (a + b)))
            }
            _ => {
                cx.unsupported(
                    format!(
                        "output `{}` without a finite range under the matlab profile (nothing \
                         fired gives the middle of the range)",
                        var.name
                    ),
                    span,
                );
                return None;
            }
        },
        // The toolkit's 0/0 when nothing fired (the maxima always find a sample).
        DefaultValue::Nc | DefaultValue::Missing
            if semantics == Semantics::Octave && method & method::TB_ZERO_MAX == 0 =>
        {
            cx.unsupported(
                format!(
                    "output `{}` without DEFAULT under the octave profile (the toolkit gives NaN \
                     when nothing fired; generate under the matlab profile, or give a DEFAULT)",
                    var.name
                ),
                span,
            );
            return None;
        }
        DefaultValue::Nc | DefaultValue::Missing => None,
    };
    if method == method::WTSUM {
        // |Σ w·z| ≤ Σ over the conclusions of |z| (every degree and weight is ≤ 1).
        let (mut bound_lo, mut bound_hi) = (0.0f64, 0.0f64);
        for &t in &var.terms {
            let z = match &block.terms[t].shape {
                Shape::Singleton { x } => x.as_const().unwrap_or_default(),
                Shape::Constant { value } => *value,
                _ => 0.0,
            };
            let k = rules_per_term.get(&t).copied().unwrap_or(0) as f64;
            bound_lo += k * z.min(0.0);
            bound_hi += k * z.max(0.0);
        }
        if !fx.fits(bound_lo) || !fx.fits(bound_hi) {
            cx.diags.push(
                Diagnostic::error(
                    codes::RANGE,
                    format!(
                        "the weighted sum (wtsum) of output `{}` can reach {bound_lo} .. \
                         {bound_hi}, which does not fit {}",
                        var.name,
                        fx.name()
                    ),
                    span,
                )
                .with_help("choose a wider `fixed` type or rescale the variable"),
            );
            return None;
        }
    }
    let mut out = OutputTables {
        method,
        act,
        accu: match accu {
            snorm::MAX | snorm::SUM | snorm::ASUM => accu,
            _ => snorm::BSUM,
        },
        min,
        span: span_raw,
        samples: 0,
        terms: table_terms(block, v, complement_of)
            .iter()
            .map(|(t, _, _)| t.index() as u8)
            .collect(),
        starts: Vec::new(),
        offsets: Vec::new(),
        mu: Vec::new(),
        cogs_term: Vec::new(),
        cogs_pos: Vec::new(),
        lin_coef: Vec::new(),
        lin_const: Vec::new(),
        sat_min: 0,
        sat_max: 0,
        default: default.unwrap_or(0),
        hold: default.is_none(),
        initial: default.unwrap_or_else(|| 0.clamp(min, max)),
    };
    if matches!(method, method::LIN_WTAVER | method::LIN_WTSUM) {
        let n_in = block.inputs().count();
        let q32 = 2f64.powi(32);
        let k_scale = 2f64.powi(fx.frac_bits as i32 + 16);
        let fits = |v: f64| v.is_finite() && v.abs() < 2f64.powi(62);
        (out.sat_min, out.sat_max) = (fx.min_raw(), fx.max_raw());
        for &t in &var.terms {
            let term = &block.terms[t];
            let h = term.height;
            let (coefs, k): (Vec<f64>, f64) = match &term.shape {
                Shape::Linear {
                    coefficients,
                    constant,
                } => (coefficients.clone(), *constant),
                Shape::Constant { value } => (Vec::new(), *value),
                Shape::Singleton { x } => (Vec::new(), x.as_const().unwrap_or_default()),
                _ => continue,
            };
            let row: Vec<f64> = (0..n_in)
                .map(|j| h * coefs.get(j).copied().unwrap_or(0.0) * q32)
                .collect();
            let k = h * k * k_scale;
            if !row.iter().all(|&c| fits(c)) || !fits(k) {
                cx.diags.push(Diagnostic::error(
                    codes::RANGE,
                    format!(
                        "the coefficients of the linear term `{}` (output `{}`) do not fit the \
                         generated code's Q32 coefficients and {} constants",
                        term.name,
                        var.name,
                        fx.name()
                    ),
                    cx.term_span(t),
                ));
                return None;
            }
            out.cogs_term.push(t.index() as u8);
            out.lin_coef.extend(row.iter().map(|&c| c.round() as i64));
            out.lin_const.push(k.round() as i64);
        }
        return Some(out);
    }
    if weighted {
        for &t in &var.terms {
            let z = match &block.terms[t].shape {
                Shape::Singleton { x } => x.as_const(),
                Shape::Constant { value } => Some(*value),
                _ => None,
            };
            if let Some(z) = z {
                let raw = fx.to_raw(z);
                let pos = if span_raw == 0 {
                    0
                } else {
                    ((raw.abs_diff(min) as f64 / span_raw as f64) * f64::from(1u32 << rt::Q_BITS))
                        .round() as u32
                };
                out.cogs_term.push(t.index() as u8);
                out.cogs_pos.push(pos);
            }
        }
        return Some(out);
    }
    let n = resolution as usize;
    out.samples = n as u16;
    out.offsets.push(0);
    if matches!(method, method::TB_SOM | method::TB_LOM) {
        // fis.c compares |x| of the samples as computed in f64: their ranks.
        let mags: Vec<f64> = (0..n)
            .map(|i| (lo + (hi - lo) / (n - 1) as f64 * i as f64).abs())
            .collect();
        let mut sorted = mags.clone();
        sorted.sort_by(f64::total_cmp);
        sorted.dedup();
        out.cogs_pos = mags
            .iter()
            .map(|m| sorted.partition_point(|s| s < m) as u32)
            .collect();
    }
    for (_, t, complement) in table_terms(block, v, complement_of) {
        let term = &block.terms[t];
        let mut column = Vec::with_capacity(n);
        for i in 0..n {
            let x = if toolbox {
                // fis.c `fisEvaluate`: `min + step·i`, step = (max − min)/(n − 1).
                lo + (hi - lo) / (n - 1) as f64 * i as f64
            } else {
                lo + (i as f64 + 0.5) * (hi - lo) / n as f64
            };
            let Some(mu) = shapes::membership(&term.shape, x, semantics) else {
                cx.unsupported(
                    format!("the {} term `{}`", shapes::name(&term.shape), term.name),
                    cx.term_span(t),
                );
                return None;
            };
            let mu = mu * term.height;
            column.push(quantize(if complement { 1.0 - mu } else { mu }));
        }
        let first = column.iter().position(|&m| m > 0).unwrap_or(0);
        let last = column.iter().rposition(|&m| m > 0).map_or(0, |l| l + 1);
        let support = column.get(first..last).unwrap_or_default();
        out.starts.push(first as u16);
        out.mu.extend_from_slice(support);
        if out.mu.len() > usize::from(u16::MAX) {
            cx.diags.push(Diagnostic::error(
                codes::LIMIT,
                format!(
                    "the sampled terms of output `{}` exceed 65535 samples",
                    var.name
                ),
                span,
            ));
            return None;
        }
        out.offsets.push(out.mu.len() as u16);
    }
    Some(out)
}

/// The fixed-point controller on the host: the generated code's computation, bit for bit.
#[derive(Debug, Clone)]
pub struct FixedEngine {
    tables: Tables,
    prev: Vec<i64>,
    raw_in: Vec<i64>,
    raw_out: Vec<i64>,
    deg: Vec<Mu>,
    acc: Vec<u32>,
    cur: Vec<u16>,
    agg: Vec<Mu>,
}

impl FixedEngine {
    /// Builds the tables of `block` (see [`build`]); diagnostics have no place (`1:1`): callers
    /// holding the front end's spans use [`Self::with_spans`].
    pub fn new(block: &FunctionBlock, options: &GenOptions) -> Result<Self, Vec<Diagnostic>> {
        Self::with_spans(block, None, options)
    }

    /// [`Self::new`] with the block's spans from the front end, which place the diagnostics
    /// on what the file wrote (as `fuzzyc gen` does).
    pub fn with_spans(
        block: &FunctionBlock,
        spans: Option<&SpanTable>,
        options: &GenOptions,
    ) -> Result<Self, Vec<Diagnostic>> {
        Ok(Self::from_tables(build(block, spans, options)?))
    }

    /// An engine over already built tables.
    pub fn from_tables(tables: Tables) -> Self {
        let n = tables.n_terms;
        Self {
            prev: tables.outputs.iter().map(|o| o.initial).collect(),
            raw_in: vec![0; tables.inputs.len()],
            raw_out: vec![0; tables.outputs.len()],
            deg: vec![0; n],
            acc: vec![0; n],
            cur: vec![0; tables.inputs.len()],
            agg: vec![0; tables.max_samples()],
            tables,
        }
    }

    /// The tables.
    pub fn tables(&self) -> &Tables {
        &self.tables
    }

    /// One step on raw bits (what the generated `step` computes from `to_bits`).
    pub fn evaluate_raw(&mut self, inputs: &[i64], outputs: &mut [i64]) {
        let Self {
            tables,
            prev,
            deg,
            acc,
            cur,
            agg,
            ..
        } = self;
        tables.with_model(|model| {
            let scratch = rt::Scratch {
                deg,
                acc,
                cur,
                agg,
                agg_zeroed: false,
            };
            fuzzy_runtime::step(model, inputs, scratch, prev, outputs)
        });
    }

    /// One step on real values: inputs are rounded to the fixed type (saturating), outputs
    /// are the exact values of the fixed-point results.
    pub fn evaluate(&mut self, inputs: &[f64], outputs: &mut [f64]) {
        let fx = self.tables.fixed;
        let mut raw_in = std::mem::take(&mut self.raw_in);
        let mut raw_out = std::mem::take(&mut self.raw_out);
        for (r, &x) in raw_in.iter_mut().zip(inputs) {
            *r = fx.to_raw(x);
        }
        self.evaluate_raw(&raw_in, &mut raw_out);
        for (o, &r) in outputs.iter_mut().zip(&raw_out) {
            *o = fx.from_raw(r);
        }
        self.raw_in = raw_in;
        self.raw_out = raw_out;
    }

    /// Forgets the `NC` state.
    pub fn reset(&mut self) {
        for (p, o) in self.prev.iter_mut().zip(&self.tables.outputs) {
            *p = o.initial;
        }
    }
}
