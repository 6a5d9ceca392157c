//! The checked intermediate representation: the contract between the front end and every back
//! end (the f64 interpreter, the fixed-point code generator, the formatter).
//!
//! # Invariants (established by [`crate::front`], relied upon by the back ends)
//!
//! * Every [`Handle`] in a [`FunctionBlock`] indexes that block's own arenas and is in bounds.
//! * Each variable's `terms` list the terms declared for it, in declaration order, and each of
//!   those terms points back at the variable.
//! * Shape parameters are **normalised to one order whatever the dialect**: the fields of each
//!   [`Shape`] variant are named and documented below, and the reader of each dialect maps its
//!   own parameter order onto them (for example jFuzzyLogic `GBELL a b m` and fuzzylite
//!   `Bell m a b` both become [`Shape::Bell`] `{ center: m, width: a, slope: b }`).
//! * Shapes are well formed: breakpoints are ordered (`a ≤ b ≤ c` …), widths and σ are
//!   positive, point lists are sorted by x with degrees in `[0, 1]`. A shape parameter may be
//!   a [`Value::Var`] (jFuzzyLogic lets a term's points name an input variable); ordering is
//!   then checked at evaluation, not here.
//! * A `RANGE` that is present has `min < max`, except an output's degenerate `(v .. v)`
//!   (fuzzylite writes `(0 .. 0)` for Takagi-Sugeno outputs), kept as written when the output's
//!   method does not sample its range.
//! * Operators that the source did not give are `None`: the semantics profile chosen at
//!   evaluation time decides their meaning (see `docs/language.md` §6), so one IR serves
//!   every profile.
//! * Rule-table rules are expanded into ordinary [`Rule`]s, numbered after the block's explicit
//!   rules, row by row; [`SpanTable`] keeps the span of each one's cell.
//!
//! # Spelling in each dialect
//!
//! | IR | iec / jFuzzyLogic | fuzzylite |
//! |---|---|---|
//! | [`Shape::Points`] | `(x, μ) (x, μ) …` | the same |
//! | [`Shape::Singleton`] | a bare number (or a variable name) | n/a: a bare number is [`Shape::Constant`] |
//! | [`Shape::Triangle`] | `TRIAN a b c` | `Triangle a b c` |
//! | [`Shape::Trapezoid`] | `TRAPE a b c d` | `Trapezoid a b c d` |
//! | [`Shape::Gaussian`] | `GAUSS mean sigma` | `Gaussian mean sigma` |
//! | [`Shape::GaussianProduct`] | `GAUSS2 m1 s1 m2 s2` | `GaussianProduct m1 s1 m2 s2` |
//! | [`Shape::Bell`] | `GBELL a b m` | `Bell m a b` |
//! | [`Shape::Sigmoid`] | `SIGM gain center` | `Sigmoid center gain` |
//! | [`Shape::Cosine`] | `COSINE half_width center` (width = 2·w) | `Cosine center width` |
//!
//! The front end's module docs list the complete table.

use serde::Serialize;
use std::fmt;
use std::marker::PhantomData;

/// A typed index into an [`Arena`]. Cheap to copy; meaningless outside its block.
#[derive(Serialize)]
#[serde(transparent)]
pub struct Handle<T> {
    index: u32,
    #[serde(skip)]
    marker: PhantomData<fn() -> T>,
}

impl<T> Handle<T> {
    /// The handle of the `index`-th item pushed into an arena.
    pub const fn new(index: u32) -> Self {
        Self {
            index,
            marker: PhantomData,
        }
    }
    /// The position in the arena, for side tables and dense per-item buffers.
    pub const fn index(self) -> usize {
        self.index as usize
    }
}

impl<T> Clone for Handle<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for Handle<T> {}
impl<T> PartialEq for Handle<T> {
    fn eq(&self, other: &Self) -> bool {
        self.index == other.index
    }
}
impl<T> Eq for Handle<T> {}
impl<T> std::hash::Hash for Handle<T> {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.index.hash(state);
    }
}
impl<T> PartialOrd for Handle<T> {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl<T> Ord for Handle<T> {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.index.cmp(&other.index)
    }
}
impl<T> fmt::Debug for Handle<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "#{}", self.index)
    }
}

/// A growable store of items addressed by [`Handle`]s.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(transparent)]
pub struct Arena<T> {
    items: Vec<T>,
}

impl<T> Default for Arena<T> {
    fn default() -> Self {
        Self { items: Vec::new() }
    }
}

impl<T> Arena<T> {
    /// Adds an item and returns its handle.
    pub fn push(&mut self, item: T) -> Handle<T> {
        let index = u32::try_from(self.items.len()).expect("arena holds fewer than 2^32 items");
        self.items.push(item);
        Handle::new(index)
    }
    /// Number of items.
    pub fn len(&self) -> usize {
        self.items.len()
    }
    /// True when the arena holds nothing.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }
    /// Items with their handles, in insertion order.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = (Handle<T>, &T)> + '_ {
        self.items
            .iter()
            .enumerate()
            .map(|(i, item)| (Handle::new(i as u32), item))
    }
    /// Handles in insertion order.
    pub fn handles(&self) -> impl ExactSizeIterator<Item = Handle<T>> + use<T> {
        (0..self.items.len() as u32).map(Handle::new)
    }
    /// Mutable access, for the front end while it lowers.
    pub fn get_mut(&mut self, handle: Handle<T>) -> &mut T {
        &mut self.items[handle.index()]
    }
    /// Mutable items with their handles, in insertion order.
    pub fn iter_mut(&mut self) -> impl ExactSizeIterator<Item = (Handle<T>, &mut T)> + '_ {
        self.items
            .iter_mut()
            .enumerate()
            .map(|(i, item)| (Handle::new(i as u32), item))
    }
    /// The items as a slice, indexed like the handles.
    pub fn as_slice(&self) -> &[T] {
        &self.items
    }
}

impl<T> std::ops::Index<Handle<T>> for Arena<T> {
    type Output = T;
    fn index(&self, handle: Handle<T>) -> &T {
        &self.items[handle.index()]
    }
}

/// A byte range in the source text (`start..end`), for diagnostics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize)]
pub struct Span {
    /// First byte.
    pub start: u32,
    /// One past the last byte.
    pub end: u32,
}

impl Span {
    /// A span from byte offsets.
    pub fn new(start: usize, end: usize) -> Self {
        Self {
            start: start as u32,
            end: end as u32,
        }
    }
    /// The smallest span covering both.
    pub fn to(self, other: Span) -> Span {
        Span {
            start: self.start.min(other.start),
            end: self.end.max(other.end),
        }
    }
    /// As a `Range<usize>`, for slicing and renderers.
    pub fn range(self) -> std::ops::Range<usize> {
        self.start as usize..self.end as usize
    }
}

/// Which of the three FCL dialects a text is written in (`docs/language.md` §1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Dialect {
    /// IEC 61131-7 with this project's extensions; what `fuzzyc fmt` writes.
    #[default]
    Iec,
    /// jFuzzyLogic 3.3.
    Jfuzzylogic,
    /// fuzzylite 6–8 (its `FclExporter` layout).
    Fuzzylite,
    /// MATLAB Fuzzy Logic Toolbox `.fis` (not FCL; read by `front::fis`).
    Fis,
    /// fuzzylite's own FuzzyLite Language (`.fll`, `docs/language.md` §10): read with the
    /// fuzzylite dialect's meanings, evaluated under the fuzzylite profile.
    Fll,
}

/// How numbers the standard leaves open are computed (`docs/language.md` §6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Semantics {
    /// The project default.
    #[default]
    Iec,
    /// As jFuzzyLogic 3.3.
    Jfuzzylogic,
    /// As pyfuzzylite 8.0.6.
    Fuzzylite,
    /// As MATLAB's classic `evalfis` (its C implementation `fis.c`).
    Matlab,
    /// As Octave's fuzzy-logic-toolkit 0.4.6 `evalfis`.
    Octave,
}

impl Semantics {
    /// `matlab` or `octave`: the Fuzzy Logic Toolbox family (samples at both ends of the range).
    pub fn is_toolbox(self) -> bool {
        matches!(self, Semantics::Matlab | Semantics::Octave)
    }
}

impl From<Dialect> for Semantics {
    fn from(dialect: Dialect) -> Self {
        match dialect {
            Dialect::Iec => Semantics::Iec,
            Dialect::Jfuzzylogic => Semantics::Jfuzzylogic,
            Dialect::Fuzzylite | Dialect::Fll => Semantics::Fuzzylite,
            Dialect::Fis => Semantics::Matlab,
        }
    }
}

/// One FCL file, lowered: its function blocks in source order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Module {
    /// The dialect the text was read as.
    pub dialect: Dialect,
    /// `FUNCTION_BLOCK`s in source order (jFuzzyLogic allows several per file).
    pub blocks: Vec<FunctionBlock>,
    /// Spans of the items of each block, parallel to `blocks`.
    #[serde(skip)]
    pub spans: Vec<SpanTable>,
}

impl Module {
    /// The block called `name` (case-insensitively, as FCL identifiers compare).
    pub fn block(&self, name: &str) -> Option<(usize, &FunctionBlock)> {
        self.blocks
            .iter()
            .enumerate()
            .find(|(_, b)| b.name.eq_ignore_ascii_case(name))
    }
}

/// Spans of one block's items, indexed by their handles' `index()` (the side table that keeps
/// spans out of the IR values).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SpanTable {
    /// The `FUNCTION_BLOCK name` header.
    pub block: Span,
    /// Declaration of each variable (its name in `VAR_INPUT`/`VAR_OUTPUT`).
    pub variables: Vec<Span>,
    /// Each term's `TERM name := shape` statement.
    pub terms: Vec<Span>,
    /// Each rule block's header.
    pub rule_blocks: Vec<Span>,
    /// Each rule, per rule block: the `RULE` statement, or the cell of a table rule.
    pub rules: Vec<Vec<Span>>,
    /// The `ACCU` setting in each variable's `DEFUZZIFY`, where one is given.
    pub defuzz_accu: Vec<Option<Span>>,
    /// The `ACCU` setting of each rule block, where one is given.
    pub rule_block_accu: Vec<Option<Span>>,
}

/// One `FUNCTION_BLOCK`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FunctionBlock {
    /// Its name, as written.
    pub name: String,
    /// Input and output variables, inputs first in declaration order, then outputs.
    pub variables: Arena<Variable>,
    /// Every term of every variable.
    pub terms: Arena<Term>,
    /// Rule blocks, evaluated in this order.
    pub rule_blocks: Arena<RuleBlock>,
    /// The `OPTION` block (`docs/language.md` §5).
    pub options: Options,
}

impl FunctionBlock {
    /// Per term, the term that is its complement `1 − μ` when a negated conclusion names it
    /// (`Consequent::complement`): terms the evaluators add after the block's terms, in term
    /// order, each `1 − μ` of its term at the output's samples.
    pub fn complement_terms(&self) -> Vec<Option<Handle<Term>>> {
        let mut negated = vec![false; self.terms.len()];
        for c in self
            .rule_blocks
            .iter()
            .flat_map(|(_, rb)| &rb.rules)
            .flat_map(|r| &r.consequents)
        {
            negated[c.term.index()] |= c.complement;
        }
        let mut next = self.terms.len() as u32;
        negated
            .iter()
            .map(|&n| {
                n.then(|| {
                    next += 1;
                    Handle::new(next - 1)
                })
            })
            .collect()
    }

    /// Input variables in declaration order.
    pub fn inputs(&self) -> impl Iterator<Item = (Handle<Variable>, &Variable)> + '_ {
        self.variables
            .iter()
            .filter(|(_, v)| v.kind == VarKind::Input)
    }
    /// Output variables in declaration order.
    pub fn outputs(&self) -> impl Iterator<Item = (Handle<Variable>, &Variable)> + '_ {
        self.variables
            .iter()
            .filter(|(_, v)| v.kind == VarKind::Output)
    }
    /// The variable called `name` (case-insensitively).
    pub fn variable(&self, name: &str) -> Option<Handle<Variable>> {
        self.variables
            .iter()
            .find(|(_, v)| v.name.eq_ignore_ascii_case(name))
            .map(|(h, _)| h)
    }
}

/// The resolutions (samples of an output universe for integral defuzzifiers) a user may ask
/// for, wherever it is given: `OPTION RESOLUTION`, `--resolution` of `eval`, `gen` and `plot`,
/// [`crate::interp::EngineOptions::resolution`], the code generator's options and a scenario's
/// `[controller] resolution`. An integral needs 2 samples; 10⁷ keeps the sample buffers of one
/// output under 100 MB (the interpreter allocates them up front). The fixed-point generator
/// allows fewer ([`crate::back::fixed::check_resolution`]).
pub const RESOLUTION_LIMITS: std::ops::RangeInclusive<u32> = 2..=10_000_000;

/// `Err` with what a resolution must be when `n` is outside [`RESOLUTION_LIMITS`]: the one check
/// of every place a resolution enters.
pub fn check_resolution(n: u32) -> Result<u32, String> {
    if RESOLUTION_LIMITS.contains(&n) {
        Ok(n)
    } else {
        Err(format!(
            "the resolution must be a whole number from {} to {}, found {n}",
            RESOLUTION_LIMITS.start(),
            RESOLUTION_LIMITS.end()
        ))
    }
}

/// Manufacturer options from the `OPTION … END_OPTION` block.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Options {
    /// `RESOLUTION := n;`: samples of the output universe for integral defuzzifiers.
    pub resolution: Option<u32>,
}

/// Whether a variable is read or computed by the block.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum VarKind {
    /// `VAR_INPUT`.
    Input,
    /// `VAR_OUTPUT`.
    Output,
}

/// An inclusive universe of discourse `[min, max]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Range {
    /// Lower end.
    #[serde(serialize_with = "serialize_f64")]
    pub min: f64,
    /// Upper end.
    #[serde(serialize_with = "serialize_f64")]
    pub max: f64,
}

/// A variable with its terms (and, for outputs, how it is defuzzified).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Variable {
    /// Its name, as written.
    pub name: String,
    /// Input or output.
    pub kind: VarKind,
    /// `RANGE := (min .. max)` from the declaration, `FUZZIFY` or `DEFUZZIFY`.
    pub range: Option<Range>,
    /// Its terms in declaration order.
    pub terms: Vec<Handle<Term>>,
    /// fuzzylite `ENABLED : FALSE` (the variable is ignored); `true` elsewhere.
    pub enabled: bool,
    /// For outputs: the `DEFUZZIFY` settings. `None` for inputs.
    pub defuzz: Option<Defuzz>,
    /// For inputs: fuzzylite's `lock-range: true` (`.fll`): the fuzzylite profile clamps the
    /// input into `RANGE` before fuzzifying it (the iec profile always does). FCL has no
    /// syntax for it.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub lock_range: bool,
}

/// The `DEFUZZIFY` settings of an output variable.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Defuzz {
    /// `METHOD : …`; `None` when absent (or fuzzylite's empty `METHOD :`).
    pub method: Option<DefuzzMethod>,
    /// `DEFAULT := …`.
    pub default: DefaultValue,
    /// fuzzylite puts `ACCU` in `DEFUZZIFY`; iec and jFuzzyLogic put it in the rule block.
    pub accu: Option<SNorm>,
    /// fuzzylite `LOCK : PREVIOUS`: keep the last value when nothing fired.
    pub lock_previous: bool,
    /// fuzzylite `LOCK : RANGE`: clamp the crisp value into `RANGE`.
    pub lock_range: bool,
    /// The resolution of this output's integral defuzzifier when it differs from the block's
    /// (`.fll` `defuzzifier: Centroid 200` on one output and another resolution on another);
    /// `None`: the block's. FCL has no syntax for it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub resolution: Option<u32>,
}

/// What an output takes when no rule fired.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum DefaultValue {
    /// No `DEFAULT` given (the profile decides: warning + NC in iec, NaN in fuzzylite).
    Missing,
    /// `DEFAULT := NC`: keep the previous value.
    Nc,
    /// `DEFAULT := v` (may be NaN in fuzzylite, `DEFAULT := nan`).
    Value(#[serde(serialize_with = "serialize_f64")] f64),
}

/// Defuzzification methods (`METHOD : …`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum DefuzzMethod {
    /// `COG`: centre of gravity, integral over the sampled universe.
    Cog,
    /// `COGS`: centre of gravity of singletons (weighted average in fuzzylite's Takagi-Sugeno).
    Cogs,
    /// `COGF`: jFuzzyLogic's centre of gravity of `FUNCTION` terms (weighted average of their
    /// crisp values).
    Cogf,
    /// `COA`: centre of area (median), integral.
    Coa,
    /// `LM`: left-most maximum, integral.
    Lm,
    /// `RM`: right-most maximum, integral.
    Rm,
    /// `MM`: mean of maximum, integral.
    Mm,
    /// fuzzylite `WeightedSum`: Σ w·z (not normalised).
    WeightedSum,
}

impl DefuzzMethod {
    /// True for the methods that sample the output universe (and so need a `RANGE`).
    pub fn is_integral(self) -> bool {
        matches!(self, Self::Cog | Self::Coa | Self::Lm | Self::Rm | Self::Mm)
    }
}

/// A term (linguistic value) of a variable.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Term {
    /// Its name, as written.
    pub name: String,
    /// The variable it belongs to.
    pub variable: Handle<Variable>,
    /// Its membership function.
    pub shape: Shape,
    /// Scale of the membership degree (fuzzylite's optional trailing height); 1 elsewhere.
    #[serde(serialize_with = "serialize_f64")]
    pub height: f64,
}

/// A shape parameter: a number, or (jFuzzyLogic) the current value of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Value {
    /// A literal (may be ±inf in fuzzylite).
    Const(#[serde(serialize_with = "serialize_f64")] f64),
    /// The value of an input variable at evaluation time.
    Var(Handle<Variable>),
}

impl Value {
    /// The literal, when there is one.
    pub fn as_const(self) -> Option<f64> {
        match self {
            Value::Const(v) => Some(v),
            Value::Var(_) => None,
        }
    }
}

/// Membership functions, one variant per distinct formula, parameters in one normalised order.
///
/// Formulas (μ before `height` scaling) follow fuzzylite's definitions unless noted; the
/// interpreter documents any peer-specific evaluation detail.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "shape", rename_all = "snake_case")]
pub enum Shape {
    /// IEC piecewise-linear points `(x, μ)`, sorted by x; constant beyond the ends.
    Points {
        /// The breakpoints.
        points: Vec<(Value, Value)>,
    },
    /// IEC singleton: μ = 1 at `x`, 0 elsewhere (for COGS).
    Singleton {
        /// Its position.
        x: Value,
    },
    /// jFuzzyLogic `SINGLETONS (x, μ) …`: several singletons in one term.
    Singletons {
        /// Positions and degrees.
        #[serde(serialize_with = "serialize_pairs")]
        points: Vec<(f64, f64)>,
    },
    /// fuzzylite `Discrete x y x y …` (linear interpolation between the pairs).
    Discrete {
        /// The pairs, sorted by x.
        #[serde(serialize_with = "serialize_pairs")]
        points: Vec<(f64, f64)>,
    },
    /// Triangle with feet `a`, `c` and peak `b`.
    Triangle {
        /// Left foot.
        a: Value,
        /// Peak.
        b: Value,
        /// Right foot.
        c: Value,
    },
    /// Trapezoid with feet `a`, `d` and shoulders `b`, `c`.
    Trapezoid {
        /// Left foot.
        a: Value,
        /// Left shoulder.
        b: Value,
        /// Right shoulder.
        c: Value,
        /// Right foot.
        d: Value,
    },
    /// fuzzylite `Rectangle start end`: 1 inside `[start, end]`.
    Rectangle {
        /// Start.
        #[serde(serialize_with = "serialize_f64")]
        start: f64,
        /// End.
        #[serde(serialize_with = "serialize_f64")]
        end: f64,
    },
    /// exp(−(x−mean)²/(2σ²)).
    Gaussian {
        /// Mean.
        mean: Value,
        /// Standard deviation (> 0).
        sigma: Value,
    },
    /// Left Gaussian below `mean1`, 1 between, right Gaussian above `mean2` (jFuzzyLogic GAUSS2,
    /// fuzzylite GaussianProduct).
    GaussianProduct {
        /// Left mean.
        #[serde(serialize_with = "serialize_f64")]
        mean1: f64,
        /// Left σ.
        #[serde(serialize_with = "serialize_f64")]
        sigma1: f64,
        /// Right mean.
        #[serde(serialize_with = "serialize_f64")]
        mean2: f64,
        /// Right σ.
        #[serde(serialize_with = "serialize_f64")]
        sigma2: f64,
    },
    /// Generalised bell 1/(1 + |(x−center)/width|^(2·slope)).
    Bell {
        /// Centre (jFuzzyLogic `m`).
        center: Value,
        /// Width (jFuzzyLogic `a`).
        width: Value,
        /// Slope (jFuzzyLogic `b`).
        slope: Value,
    },
    /// 1/(1 + exp(−slope·(x − inflection))).
    Sigmoid {
        /// Inflection point (jFuzzyLogic `center`).
        inflection: Value,
        /// Slope (jFuzzyLogic `gain`).
        slope: Value,
    },
    /// jFuzzyLogic `DSIGM gain1 center1 gain2 center2`: sigmoid(gain1, center1) − sigmoid(gain2,
    /// center2), clamped to [0, 1] as jFuzzyLogic does.
    SigmoidDifferenceJ {
        /// First slope.
        #[serde(serialize_with = "serialize_f64")]
        slope1: f64,
        /// First inflection.
        #[serde(serialize_with = "serialize_f64")]
        inflection1: f64,
        /// Second slope.
        #[serde(serialize_with = "serialize_f64")]
        slope2: f64,
        /// Second inflection.
        #[serde(serialize_with = "serialize_f64")]
        inflection2: f64,
    },
    /// fuzzylite `SigmoidDifference left rising falling right`: |s(rising, left) − s(falling, right)|.
    SigmoidDifference {
        /// Left inflection.
        #[serde(serialize_with = "serialize_f64")]
        left: f64,
        /// Rising slope.
        #[serde(serialize_with = "serialize_f64")]
        rising: f64,
        /// Falling slope.
        #[serde(serialize_with = "serialize_f64")]
        falling: f64,
        /// Right inflection.
        #[serde(serialize_with = "serialize_f64")]
        right: f64,
    },
    /// fuzzylite `SigmoidProduct left rising falling right`: s(rising, left)·s(falling, right).
    SigmoidProduct {
        /// Left inflection.
        #[serde(serialize_with = "serialize_f64")]
        left: f64,
        /// Rising slope.
        #[serde(serialize_with = "serialize_f64")]
        rising: f64,
        /// Falling slope.
        #[serde(serialize_with = "serialize_f64")]
        falling: f64,
        /// Right inflection.
        #[serde(serialize_with = "serialize_f64")]
        right: f64,
    },
    /// Raised cosine ½(1 + cos(2π(x−center)/width)) on `[center − width/2, center + width/2]`
    /// (jFuzzyLogic `COSINE w c` has `width = 2w`).
    Cosine {
        /// Centre.
        center: Value,
        /// Full width of the support.
        width: Value,
    },
    /// fuzzylite `PiShape bottomLeft topLeft topRight bottomRight` (S-shape up, Z-shape down).
    PiShape {
        /// Left foot.
        #[serde(serialize_with = "serialize_f64")]
        bottom_left: f64,
        /// Left shoulder.
        #[serde(serialize_with = "serialize_f64")]
        top_left: f64,
        /// Right shoulder.
        #[serde(serialize_with = "serialize_f64")]
        top_right: f64,
        /// Right foot.
        #[serde(serialize_with = "serialize_f64")]
        bottom_right: f64,
    },
    /// fuzzylite `Spike center width`: exp(−|10/width·(x − center)|).
    Spike {
        /// Centre.
        #[serde(serialize_with = "serialize_f64")]
        center: f64,
        /// Width.
        #[serde(serialize_with = "serialize_f64")]
        width: f64,
    },
    /// fuzzylite `Binary start direction`: 1 on the side of `start` that `direction` points to.
    Binary {
        /// Threshold.
        #[serde(serialize_with = "serialize_f64")]
        start: f64,
        /// Positive: x ≥ start; negative: x ≤ start.
        #[serde(serialize_with = "serialize_f64")]
        direction: f64,
    },
    /// fuzzylite `Concave inflection end`.
    Concave {
        /// Inflection.
        #[serde(serialize_with = "serialize_f64")]
        inflection: f64,
        /// End.
        #[serde(serialize_with = "serialize_f64")]
        end: f64,
    },
    /// fuzzylite `Ramp start end` (rising when start < end, falling otherwise).
    Ramp {
        /// Where μ = 0.
        #[serde(serialize_with = "serialize_f64")]
        start: f64,
        /// Where μ = 1.
        #[serde(serialize_with = "serialize_f64")]
        end: f64,
    },
    /// fuzzylite `SShape start end` (smooth step up).
    SShape {
        /// Foot.
        #[serde(serialize_with = "serialize_f64")]
        start: f64,
        /// Shoulder.
        #[serde(serialize_with = "serialize_f64")]
        end: f64,
    },
    /// fuzzylite `ZShape start end` (smooth step down).
    ZShape {
        /// Shoulder.
        #[serde(serialize_with = "serialize_f64")]
        start: f64,
        /// Foot.
        #[serde(serialize_with = "serialize_f64")]
        end: f64,
    },
    /// fuzzylite `Arc start end` (quarter circle).
    Arc {
        /// Where μ = 0.
        #[serde(serialize_with = "serialize_f64")]
        start: f64,
        /// Where μ = 1.
        #[serde(serialize_with = "serialize_f64")]
        end: f64,
    },
    /// fuzzylite `SemiEllipse start end`.
    SemiEllipse {
        /// Left end.
        #[serde(serialize_with = "serialize_f64")]
        start: f64,
        /// Right end.
        #[serde(serialize_with = "serialize_f64")]
        end: f64,
    },
    /// Takagi-Sugeno constant output.
    Constant {
        /// The value.
        #[serde(serialize_with = "serialize_f64")]
        value: f64,
    },
    /// Takagi-Sugeno linear output: Σ `coefficients[i]·input_i` + constant, over the block's
    /// input variables in declaration order.
    Linear {
        /// One per input variable.
        #[serde(serialize_with = "serialize_vec")]
        coefficients: Vec<f64>,
        /// The constant term.
        #[serde(serialize_with = "serialize_f64")]
        constant: f64,
    },
    /// A formula of the inputs (fuzzylite `Function`, jFuzzyLogic `FUNCTION`).
    Function {
        /// The formula.
        expr: Expr,
    },
}

impl Shape {
    /// A monotonic term (fuzzylite's Tsukamoto terms): its degree determines x.
    pub fn is_monotonic(&self) -> bool {
        matches!(
            self,
            Self::Arc { .. }
                | Self::Concave { .. }
                | Self::Ramp { .. }
                | Self::Sigmoid { .. }
                | Self::SShape { .. }
                | Self::ZShape { .. }
        )
    }

    /// A term a weighted defuzzifier (COGS, weighted average or sum) can use: one crisp value
    /// per activation (singletons, Takagi-Sugeno terms, Tsukamoto terms).
    pub fn is_weighted(&self) -> bool {
        matches!(
            self,
            Self::Singleton { .. }
                | Self::Singletons { .. }
                | Self::Constant { .. }
                | Self::Linear { .. }
                | Self::Function { .. }
        ) || self.is_monotonic()
    }
}

/// A formula of fuzzylite `Function` / jFuzzyLogic `FUNCTION` terms.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "expr", rename_all = "snake_case")]
pub enum Expr {
    /// A literal.
    Num {
        /// Its value.
        #[serde(serialize_with = "serialize_f64")]
        value: f64,
    },
    /// The current value of a variable. In a membership `Function` term, the term's own
    /// variable stands for the point `x` where the membership is evaluated (fuzzylite's `x`).
    Var {
        /// The variable.
        var: Handle<Variable>,
    },
    /// `−a`.
    Neg {
        /// Operand.
        arg: Box<Expr>,
    },
    /// `a op b`.
    Binary {
        /// Operator.
        op: BinOp,
        /// Left operand.
        lhs: Box<Expr>,
        /// Right operand.
        rhs: Box<Expr>,
    },
    /// `f(a, …)`.
    Call {
        /// The function.
        func: Func,
        /// Arguments.
        args: Vec<Expr>,
    },
}

/// Binary operators of [`Expr`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BinOp {
    /// `+`.
    Add,
    /// `-`.
    Sub,
    /// `*`.
    Mul,
    /// `/`.
    Div,
    /// `%` (fmod).
    Rem,
    /// `^`.
    Pow,
}

/// Functions callable in [`Expr`] (fuzzylite's and jFuzzyLogic's built-ins).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
#[allow(missing_docs)]
pub enum Func {
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Atan2,
    Sinh,
    Cosh,
    Tanh,
    Exp,
    Log,
    Log10,
    Sqrt,
    Abs,
    Floor,
    Ceil,
    Round,
    Pow,
    Fmod,
    Min,
    Max,
    /// fuzzylite `eq(a, b)`: 1 when a = b, else 0.
    Eq,
    /// fuzzylite `neq(a, b)`: 1 when a ≠ b, else 0.
    Neq,
    /// fuzzylite `lt(a, b)`: 1 when a < b, else 0.
    Lt,
    /// fuzzylite `le(a, b)`: 1 when a ≤ b, else 0.
    Le,
    /// fuzzylite `gt(a, b)`: 1 when a > b, else 0.
    Gt,
    /// fuzzylite `ge(a, b)`: 1 when a ≥ b, else 0.
    Ge,
}

/// AND operators (t-norms): `AND : …` and `ACT : …`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum TNorm {
    /// `MIN`.
    Min,
    /// `PROD`.
    Prod,
    /// `BDIF`: max(0, a + b − 1).
    BoundedDiff,
    /// `DMIN`: drastic product.
    DrasticProd,
    /// `NIPMIN`: nilpotent minimum.
    NilpotentMin,
    /// `HAMACHER`: Hamacher product.
    HamacherProd,
    /// `EPROD`: Einstein product.
    EinsteinProd,
}

/// OR operators (s-norms): `OR : …` and `ACCU : …`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum SNorm {
    /// `MAX`.
    Max,
    /// `ASUM` / `PROBOR`: a + b − ab.
    ProbSum,
    /// `BSUM`: min(1, a + b).
    BoundedSum,
    /// `NSUM`: (a + b)/max(1, a + b).
    NormalizedSum,
    /// `DMAX`: drastic sum.
    DrasticSum,
    /// `NIPMAX`: nilpotent maximum.
    NilpotentMax,
    /// `EINSTEIN` / `ESUM`: Einstein sum.
    EinsteinSum,
    /// `HSUM`: Hamacher sum.
    HamacherSum,
    /// `SUM`: unbounded a + b (jFuzzyLogic's default accumulation).
    Sum,
}

/// Hedges, outermost first as written (`not extremely Old` is `[Not, Extremely]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Hedge {
    /// `IS NOT` / fuzzylite `not`: 1 − μ.
    Not,
    /// μ².
    Very,
    /// √μ.
    Somewhat,
    /// μ³.
    Extremely,
    /// fuzzylite `seldom`.
    Seldom,
    /// 1 whatever μ.
    Any,
    /// μ^(n/10): the toolbox's hedge digits in a condition (MF index `k.3` is μ³; Octave's
    /// fuzzy-logic-toolkit, `get_mf_index_and_hedge`). `.2` and `.05` are read as `Very` and
    /// `Somewhat`.
    Power(u8),
    /// μ^(10/n): the toolbox's hedge digits in a Sugeno conclusion, applied to the rule's
    /// degree (`height ^ (1 / hedge)`).
    Root(u8),
}

impl Hedge {
    /// One of the toolbox's numeric hedges, which only a `.fis` can say.
    pub fn is_toolbox(self) -> bool {
        matches!(self, Hedge::Power(_) | Hedge::Root(_))
    }
}

/// A rule block (`RULEBLOCK name … END_RULEBLOCK`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RuleBlock {
    /// Its name; `None` when the source gave none (fuzzylite, cinthia.fcl).
    pub name: Option<String>,
    /// `AND : …` (`OR` alone sets its dual, per `docs/language.md` §1; `None` when neither was given).
    pub and: Option<TNorm>,
    /// `OR : …` (or the dual of `AND`).
    pub or: Option<SNorm>,
    /// `ACT : …` (`MIN` or `PROD`; fuzzylite also allows other t-norms).
    pub act: Option<TNorm>,
    /// `ACCU : …` in the rule block (iec, jFuzzyLogic).
    pub accu: Option<SNorm>,
    /// fuzzylite `ENABLED : FALSE` skips the block.
    pub enabled: bool,
    /// fuzzylite's activation method (`.fll` `activation:`): which rules fire, and with what
    /// degree. FCL has no syntax for it: always [`Activation::General`] there.
    #[serde(skip_serializing_if = "Activation::is_general")]
    pub activation: Activation,
    /// Rules in evaluation order: explicit rules, then expanded table rules.
    pub rules: Vec<Rule>,
}

/// fuzzylite's activation methods (its `Activation` classes): after the rules' activation
/// degrees (weight × antecedent) are computed, which rules fire and with what degree.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub enum Activation {
    /// Every rule fires with its degree.
    #[default]
    General,
    /// Each rule's degree divided by the sum of the block's degrees.
    Proportional,
    /// The first `n` rules (in order) whose degree is at least `threshold` (and above 0).
    First {
        /// How many rules.
        n: u32,
        /// The smallest degree that fires.
        #[serde(serialize_with = "serialize_f64")]
        threshold: f64,
    },
    /// The last `n` rules whose degree is at least `threshold` (and above 0).
    Last {
        /// How many rules.
        n: u32,
        /// The smallest degree that fires.
        #[serde(serialize_with = "serialize_f64")]
        threshold: f64,
    },
    /// The `n` rules of highest degree above 0 (ties: the earlier rule first).
    Highest {
        /// How many rules.
        n: u32,
    },
    /// The `n` rules of lowest degree above 0 (ties: the earlier rule first).
    Lowest {
        /// How many rules.
        n: u32,
    },
    /// The rules whose degree compares to `value` as `comparison` says.
    Threshold {
        /// How the degree is compared.
        comparison: Comparison,
        /// With what.
        #[serde(serialize_with = "serialize_f64")]
        value: f64,
    },
}

impl Activation {
    /// The default: every rule fires with its own degree.
    pub fn is_general(&self) -> bool {
        *self == Activation::General
    }
}

/// The comparison of fuzzylite's `Threshold` activation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum Comparison {
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `==`
    Eq,
    /// `!=`
    Ne,
    /// `>=`
    Ge,
    /// `>`
    Gt,
}

impl Comparison {
    /// From fuzzylite's operator text.
    pub fn parse(s: &str) -> Option<Comparison> {
        Some(match s {
            "<" => Comparison::Lt,
            "<=" => Comparison::Le,
            "==" => Comparison::Eq,
            "!=" => Comparison::Ne,
            ">=" => Comparison::Ge,
            ">" => Comparison::Gt,
            _ => return None,
        })
    }
    /// fuzzylite's operator text.
    pub fn symbol(self) -> &'static str {
        match self {
            Comparison::Lt => "<",
            Comparison::Le => "<=",
            Comparison::Eq => "==",
            Comparison::Ne => "!=",
            Comparison::Ge => ">=",
            Comparison::Gt => ">",
        }
    }
    /// `degree (self) value`.
    pub fn holds(self, degree: f64, value: f64) -> bool {
        match self {
            Comparison::Lt => degree < value,
            Comparison::Le => degree <= value,
            Comparison::Eq => degree == value,
            Comparison::Ne => degree != value,
            Comparison::Ge => degree >= value,
            Comparison::Gt => degree > value,
        }
    }
}

/// One rule.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rule {
    /// The number in `RULE n :` (`None` for table rules and unnumbered fuzzylite rules).
    pub number: Option<u32>,
    /// The `IF` part.
    pub antecedent: Antecedent,
    /// The `THEN` part, in order.
    pub consequents: Vec<Consequent>,
}

/// The condition of a rule, as an expression tree.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "op", rename_all = "lowercase")]
pub enum Antecedent {
    /// `var IS [hedges] term`.
    Is {
        /// The variable (an input, or an output in a later rule block).
        var: Handle<Variable>,
        /// The term of `var`.
        term: Handle<Term>,
        /// Hedges, outermost first (`IS NOT` gives `[Not]`).
        hedges: Vec<Hedge>,
    },
    /// `NOT (…)`.
    Not {
        /// Operand.
        arg: Box<Antecedent>,
    },
    /// `a AND b` with the block's AND.
    And {
        /// Left.
        lhs: Box<Antecedent>,
        /// Right.
        rhs: Box<Antecedent>,
    },
    /// `a OR b` with the block's OR.
    Or {
        /// Left.
        lhs: Box<Antecedent>,
        /// Right.
        rhs: Box<Antecedent>,
    },
}

/// One conclusion `var IS [hedges] term [WITH weight]`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Consequent {
    /// An output variable.
    pub var: Handle<Variable>,
    /// A term of `var`.
    pub term: Handle<Term>,
    /// Hedges (fuzzylite allows them in conclusions). They act on the rule's degree, not on
    /// the term: a `Hedge::Not` here is `1 − degree` (pyfuzzylite's `Consequent.modify`).
    pub hedges: Vec<Hedge>,
    /// The conclusion is about the complement of `term`: `1 − μ(x)` at each sample of the
    /// output's universe, before the implication (MATLAB's negative output index in a Mamdani
    /// `.fis` rule, fis.c `fisFinalOutputMf2`). Only an output with an integral defuzzifier can
    /// have it (resolve refuses it on a weighted output, E0603); only the `.fis` reader sets
    /// it and only the `.fis` writer can write it (FCL and FLL have no such conclusion).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub complement: bool,
    /// `WITH w`: degree = w × antecedent degree, before activation; 1 when absent. A fuzzylite
    /// rule-level `with` is copied onto each of the rule's conclusions.
    #[serde(serialize_with = "serialize_f64")]
    pub weight: f64,
}

/// [`serialize_f64`] for each element.
fn serialize_vec<S: serde::Serializer>(values: &[f64], serializer: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeSeq;
    struct F(f64);
    impl Serialize for F {
        fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            serialize_f64(&self.0, s)
        }
    }
    let mut seq = serializer.serialize_seq(Some(values.len()))?;
    for v in values {
        seq.serialize_element(&F(*v))?;
    }
    seq.end()
}

/// [`serialize_f64`] for each coordinate of `(x, y)` pairs.
fn serialize_pairs<S: serde::Serializer>(
    values: &[(f64, f64)],
    serializer: S,
) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeSeq;
    struct P(f64, f64);
    impl Serialize for P {
        fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            serialize_vec(&[self.0, self.1], s)
        }
    }
    let mut seq = serializer.serialize_seq(Some(values.len()))?;
    for (x, y) in values {
        seq.serialize_element(&P(*x, *y))?;
    }
    seq.end()
}

/// Serialises NaN and the infinities as strings so the JSON dump stays valid JSON.
fn serialize_f64<S: serde::Serializer>(value: &f64, serializer: S) -> Result<S::Ok, S::Error> {
    if value.is_finite() {
        serializer.serialize_f64(*value)
    } else if value.is_nan() {
        serializer.serialize_str("nan")
    } else if *value > 0.0 {
        serializer.serialize_str("inf")
    } else {
        serializer.serialize_str("-inf")
    }
}
