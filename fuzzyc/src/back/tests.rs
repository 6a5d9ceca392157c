//! Back-end tests on hand-built IR: accuracy against the f64 interpreter (the oracle) at the
//! same resolution, and the diagnostics of unsupported constructs.

use super::fixed::{FixedEngine, FixedType, GenOptions};
use crate::interp::{Engine, EngineOptions};
use crate::ir::{
    Antecedent, Arena, Consequent, DefaultValue, Defuzz, DefuzzMethod, FunctionBlock, Handle,
    Hedge, Options, Range, Rule, RuleBlock, SNorm, Shape, TNorm, Term, Value::Const as C, VarKind,
    Variable,
};

/// A small IR builder for fixtures.
pub(crate) struct B {
    pub fb: FunctionBlock,
}

impl B {
    pub fn new(name: &str) -> Self {
        Self {
            fb: FunctionBlock {
                name: name.into(),
                variables: Arena::default(),
                terms: Arena::default(),
                rule_blocks: Arena::default(),
                options: Options::default(),
            },
        }
    }
    pub fn input(&mut self, name: &str, min: f64, max: f64) -> Handle<Variable> {
        self.fb.variables.push(Variable {
            name: name.into(),
            kind: VarKind::Input,
            range: Some(Range { min, max }),
            terms: Vec::new(),
            enabled: true,
            defuzz: None,
            lock_range: false,
        })
    }
    pub fn output(
        &mut self,
        name: &str,
        min: f64,
        max: f64,
        method: DefuzzMethod,
        default: DefaultValue,
    ) -> Handle<Variable> {
        self.fb.variables.push(Variable {
            name: name.into(),
            kind: VarKind::Output,
            range: Some(Range { min, max }),
            terms: Vec::new(),
            enabled: true,
            defuzz: Some(Defuzz {
                method: Some(method),
                default,
                accu: None,
                lock_previous: false,
                lock_range: false,
                resolution: None,
            }),
            lock_range: false,
        })
    }
    pub fn term(&mut self, var: Handle<Variable>, name: &str, shape: Shape) -> Handle<Term> {
        let h = self.fb.terms.push(Term {
            name: name.into(),
            variable: var,
            shape,
            height: 1.0,
        });
        self.fb.variables.get_mut(var).terms.push(h);
        h
    }
    /// `n` triangles evenly covering `[min, max]` (shoulders at the ends).
    pub fn partition(
        &mut self,
        var: Handle<Variable>,
        n: usize,
        singletons: bool,
    ) -> Vec<Handle<Term>> {
        let r = self.fb.variables[var].range.unwrap();
        let step = (r.max - r.min) / (n - 1) as f64;
        (0..n)
            .map(|i| {
                let c = r.min + step * i as f64;
                let shape = if singletons {
                    Shape::Singleton { x: C(c) }
                } else {
                    Shape::Triangle {
                        a: C(c - step),
                        b: C(c),
                        c: C(c + step),
                    }
                };
                self.term(var, &format!("t{i}"), shape)
            })
            .collect()
    }
    pub fn block(&mut self, and: TNorm, or: SNorm, act: TNorm, accu: SNorm, rules: Vec<Rule>) {
        self.fb.rule_blocks.push(RuleBlock {
            name: Some("rb".into()),
            and: Some(and),
            or: Some(or),
            act: Some(act),
            accu: Some(accu),
            enabled: true,
            activation: crate::ir::Activation::General,
            rules,
        });
    }
}

pub(crate) fn is(fb: &FunctionBlock, var: Handle<Variable>, term: Handle<Term>) -> Antecedent {
    let _ = fb;
    Antecedent::Is {
        var,
        term,
        hedges: Vec::new(),
    }
}

pub(crate) fn then(var: Handle<Variable>, term: Handle<Term>, weight: f64) -> Consequent {
    Consequent {
        var,
        term,
        hedges: Vec::new(),
        complement: false,
        weight,
    }
}

pub(crate) fn and(a: Antecedent, b: Antecedent) -> Antecedent {
    Antecedent::And {
        lhs: Box::new(a),
        rhs: Box::new(b),
    }
}

/// The 9×9 table controller of `rules/bench_9x9.fcl`: cell (i, j) concludes term
/// clamp(i + j − 4) of the output.
pub(crate) fn table_9x9(method: DefuzzMethod) -> FunctionBlock {
    let mut b = B::new("bench_9x9");
    let e = b.input("error", -1.0, 1.0);
    let de = b.input("derror", -1.0, 1.0);
    let u = b.output("valve", -1.0, 1.0, method, DefaultValue::Value(0.0));
    let te = b.partition(e, 9, false);
    let tde = b.partition(de, 9, false);
    let tu = b.partition(u, 9, method == DefuzzMethod::Cogs);
    let mut rules = Vec::new();
    for (i, &ti) in te.iter().enumerate() {
        for (j, &tj) in tde.iter().enumerate() {
            let k = (i + j).saturating_sub(4).min(8);
            rules.push(Rule {
                number: None,
                antecedent: and(is(&b.fb, e, ti), is(&b.fb, de, tj)),
                consequents: vec![then(u, tu[k], 1.0)],
            });
        }
    }
    b.block(TNorm::Min, SNorm::Max, TNorm::Min, SNorm::Max, rules);
    b.fb
}

/// Smooth shapes, OR/NOT/hedges, PROD activation with bounded-sum accumulation, a weight,
/// two outputs (one COGS) and a second rule block.
pub(crate) fn shapes_fixture() -> FunctionBlock {
    let mut b = B::new("shapes");
    let x = b.input("x", 0.0, 10.0);
    let y = b.input("y", -5.0, 5.0);
    let out = b.output("out", 0.0, 100.0, DefuzzMethod::Cog, DefaultValue::Nc);
    let s = b.output(
        "s",
        -1.0,
        1.0,
        DefuzzMethod::Cogs,
        DefaultValue::Value(0.25),
    );
    let xg = b.term(
        x,
        "gauss",
        Shape::Gaussian {
            mean: C(3.0),
            sigma: C(1.5),
        },
    );
    let xb = b.term(
        x,
        "bell",
        Shape::Bell {
            center: C(7.0),
            width: C(2.0),
            slope: C(3.0),
        },
    );
    let xt = b.term(
        x,
        "trap",
        Shape::Trapezoid {
            a: C(4.0),
            b: C(5.0),
            c: C(6.0),
            d: C(9.0),
        },
    );
    let ys = b.term(
        y,
        "sig",
        Shape::Sigmoid {
            inflection: C(0.0),
            slope: C(2.0),
        },
    );
    let yc = b.term(
        y,
        "cos",
        Shape::Cosine {
            center: C(-2.0),
            width: C(4.0),
        },
    );
    let yp = b.term(
        y,
        "pts",
        Shape::Points {
            points: vec![(C(-5.0), C(1.0)), (C(-1.0), C(0.2)), (C(2.0), C(0.0))],
        },
    );
    let lo = b.term(
        out,
        "lo",
        Shape::Triangle {
            a: C(0.0),
            b: C(0.0),
            c: C(50.0),
        },
    );
    let mid = b.term(
        out,
        "mid",
        Shape::Gaussian {
            mean: C(50.0),
            sigma: C(12.0),
        },
    );
    let hi = b.term(
        out,
        "hi",
        Shape::Trapezoid {
            a: C(50.0),
            b: C(80.0),
            c: C(100.0),
            d: C(100.0),
        },
    );
    let sn = b.term(s, "neg", Shape::Singleton { x: C(-1.0) });
    let sz = b.term(s, "zero", Shape::Singleton { x: C(0.0) });
    let sp = b.term(s, "pos", Shape::Singleton { x: C(0.8) });
    let rule = |a, c: Vec<Consequent>| Rule {
        number: None,
        antecedent: a,
        consequents: c,
    };
    let hedged = |var, term, hedges: Vec<Hedge>| Antecedent::Is { var, term, hedges };
    let fb = &b.fb;
    let r1 = vec![
        rule(
            Antecedent::Or {
                lhs: Box::new(is(fb, x, xg)),
                rhs: Box::new(is(fb, y, yc)),
            },
            vec![then(out, lo, 1.0)],
        ),
        // `somewhat` and `seldom` magnify the (≤ 1.2e-4) error of a sampled smooth shape near
        // μ = 0, so they are applied to exactly tabulated piecewise-linear shapes here.
        rule(hedged(y, yp, vec![Hedge::Seldom]), vec![then(out, lo, 0.3)]),
        rule(
            and(
                hedged(x, xb, vec![Hedge::Very]),
                Antecedent::Not {
                    arg: Box::new(is(fb, y, ys)),
                },
            ),
            vec![then(out, mid, 0.8), then(s, sn, 1.0)],
        ),
        rule(
            and(
                hedged(x, xt, vec![Hedge::Somewhat]),
                hedged(y, ys, vec![Hedge::Very]),
            ),
            vec![then(out, hi, 1.0)],
        ),
        rule(
            hedged(y, yp, vec![Hedge::Not, Hedge::Extremely]),
            vec![then(out, mid, 0.5), then(s, sp, 1.0)],
        ),
    ];
    b.block(
        TNorm::Prod,
        SNorm::ProbSum,
        TNorm::Prod,
        SNorm::BoundedSum,
        r1,
    );
    let fb = &b.fb;
    let r2 = vec![
        rule(and(is(fb, x, xg), is(fb, y, ys)), vec![then(s, sz, 1.0)]),
        rule(is(fb, x, xt), vec![then(s, sp, 0.6)]),
        // Keeps both outputs' total activation away from 0, where a ratio of degrees is
        // ill-conditioned in any fixed-point format.
        rule(
            Antecedent::Is {
                var: y,
                term: ys,
                hedges: vec![Hedge::Any],
            },
            vec![then(out, mid, 0.2), then(s, sz, 0.2)],
        ),
    ];
    b.block(TNorm::Min, SNorm::Max, TNorm::Prod, SNorm::BoundedSum, r2);
    b.fb
}

/// Max |fixed − f64| over an `n × n` grid of the inputs' ranges, per output, as a fraction of
/// each output's range.
pub(crate) fn max_error(fb: &FunctionBlock, options: &GenOptions, n: usize) -> Vec<f64> {
    let mut fixed = FixedEngine::new(fb, options).expect("fixed engine");
    let resolution = Some(fixed.tables().resolution);
    let mut oracle = Engine::new(
        fb,
        &EngineOptions {
            resolution,
            ..Default::default()
        },
    )
    .expect("interpreter");
    let ranges: Vec<Range> = fb.inputs().map(|(_, v)| v.range.unwrap()).collect();
    let outs: Vec<f64> = fb
        .outputs()
        .map(|(_, v)| {
            let r = v.range.unwrap();
            r.max - r.min
        })
        .collect();
    let mut worst = vec![0.0f64; outs.len()];
    let (mut a, mut b) = (vec![0.0; outs.len()], vec![0.0; outs.len()]);
    for i in 0..n {
        for j in 0..n {
            let x = [
                ranges[0].min + (ranges[0].max - ranges[0].min) * i as f64 / (n - 1) as f64,
                ranges[1].min + (ranges[1].max - ranges[1].min) * j as f64 / (n - 1) as f64,
            ];
            // Compare on the input the fixed engine actually sees.
            let fx = options.fixed;
            let xq = [fx.from_raw(fx.to_raw(x[0])), fx.from_raw(fx.to_raw(x[1]))];
            fixed.evaluate(&xq, &mut a);
            oracle.evaluate(&xq, &mut b);
            for k in 0..outs.len() {
                assert!(b[k].is_finite(), "oracle gave {} at {xq:?}", b[k]);
                let e = (a[k] - b[k]).abs() / outs[k];
                if e > worst[k] && std::env::var_os("FUZZY_DEBUG").is_some() {
                    eprintln!("output {k} at {xq:?}: fixed {} f64 {}", a[k], b[k]);
                }
                worst[k] = worst[k].max(e);
            }
        }
    }
    worst
}

#[test]
fn table_9x9_cog_within_a_thousandth() {
    let err = max_error(&table_9x9(DefuzzMethod::Cog), &GenOptions::default(), 317);
    assert!(err[0] <= 1e-3, "{err:?}");
}

#[test]
fn table_9x9_cogs_within_a_thousandth() {
    let err = max_error(&table_9x9(DefuzzMethod::Cogs), &GenOptions::default(), 317);
    assert!(err[0] <= 1e-3, "{err:?}");
}

#[test]
fn shapes_and_operators_within_a_thousandth() {
    let err = max_error(&shapes_fixture(), &GenOptions::default(), 317);
    assert!(err.iter().all(|&e| e <= 1e-3), "{err:?}");
}

#[test]
fn other_fixed_types() {
    for name in ["I8F24", "I32F32"] {
        let options = GenOptions {
            fixed: FixedType::parse(name).unwrap(),
            ..Default::default()
        };
        let err = max_error(&table_9x9(DefuzzMethod::Cog), &options, 101);
        assert!(err[0] <= 1e-3, "{name}: {err:?}");
    }
}

/// A second rule block reads the activation of the first block's output terms (iec: "its
/// activation so far"), through rule tables and programs alike.
#[test]
fn rules_reading_outputs() {
    let mut b = B::new("reads");
    let x = b.input("x", -1.0, 1.0);
    let y = b.input("y", -1.0, 1.0);
    let a = b.output("a", -1.0, 1.0, DefuzzMethod::Cog, DefaultValue::Value(0.0));
    let c = b.output("c", 0.0, 1.0, DefuzzMethod::Cogs, DefaultValue::Value(0.0));
    let tx = b.partition(x, 3, false);
    let ty = b.partition(y, 3, false);
    let ta = b.partition(a, 3, false);
    let tc = b.partition(c, 3, true);
    let mut first = Vec::new();
    for (i, &ti) in tx.iter().enumerate() {
        for (j, &tj) in ty.iter().enumerate() {
            first.push(Rule {
                number: None,
                antecedent: and(is(&b.fb, x, ti), is(&b.fb, y, tj)),
                consequents: vec![then(a, ta[(i + j) / 2], 1.0)],
            });
        }
    }
    b.block(TNorm::Min, SNorm::Max, TNorm::Min, SNorm::Max, first);
    let second = (0..3)
        .map(|k| Rule {
            number: None,
            antecedent: and(is(&b.fb, a, ta[k]), is(&b.fb, x, tx[k])),
            consequents: vec![then(c, tc[k], 1.0)],
        })
        .collect();
    b.block(TNorm::Min, SNorm::Max, TNorm::Min, SNorm::Max, second);
    let tables = super::fixed::build(&b.fb, None, &GenOptions::default()).unwrap();
    assert!(tables.reads_outputs);
    let err = max_error(&b.fb, &GenOptions::default(), 317);
    assert!(err.iter().all(|&e| e <= 1e-3), "{err:?}");
    // The second output depends on what the first block concluded.
    let mut engine = FixedEngine::new(&b.fb, &GenOptions::default()).unwrap();
    let mut out = [0.0; 2];
    engine.evaluate(&[-1.0, -1.0], &mut out);
    let low = out[1];
    engine.evaluate(&[1.0, 1.0], &mut out);
    assert!(out[1] > low + 0.4, "{low} {}", out[1]);
}

/// Where the builder dropped the clamp of the fuzzification slots, every raw input of every
/// interval keeps every slot inside `0..=ONE` (exhaustively), and a slot pushed out of range
/// is detected.
#[test]
fn unclamped_slots_stay_in_range() {
    use super::fixed::{build, needs_clamp};
    use fuzzy_runtime::{ONE, model::slot_value};
    let mut blocks = vec![table_9x9(DefuzzMethod::Cog), shapes_fixture()];
    blocks.push(probe(
        Shape::Gaussian {
            mean: C(0.3),
            sigma: C(0.2),
        },
        -1.0,
        1.0,
    ));
    let mut checked = 0u64;
    for fb in &blocks {
        let tables = build(fb, None, &GenOptions::default()).unwrap();
        for it in &tables.inputs {
            assert!(
                !it.clamp,
                "{}: the proof should hold for these shapes",
                fb.name
            );
            let width = usize::from(it.width);
            for k in 1..it.breaks.len() {
                let len = it.breaks[k] - it.anchors[k];
                for s in k * width..(k + 1) * width {
                    for dx in 0..len {
                        let v =
                            slot_value(it.slot_mu[s], it.slot_slope[s], u32::from(it.shift), dx);
                        assert!((0..=i64::from(ONE)).contains(&v), "{}: slot {s}", fb.name);
                        checked += 1;
                    }
                }
            }
            let mut bad = it.clone();
            let s = (1..bad.slot_slope.len())
                .find(|&s| bad.slot_slope[s] > 0)
                .unwrap();
            bad.slot_mu[s] = ONE;
            assert!(needs_clamp(&bad));
        }
    }
    assert!(checked > 100_000, "{checked}");
}

/// COA blocks default to [`COA_RESOLUTION`](super::COA_RESOLUTION) samples, the others to
/// [`DEFAULT_RESOLUTION`](super::DEFAULT_RESOLUTION); the file's option and the caller's win.
#[test]
fn default_resolution_by_method() {
    use super::{COA_RESOLUTION, DEFAULT_RESOLUTION};
    use crate::resolve::{Options, resolve};
    let resolution = |block: &FunctionBlock, caller: Option<u32>| {
        let options = Options {
            resolution: caller,
            ..Options::default()
        };
        super::fixed::resolution(&resolve(block, &options).unwrap())
    };
    let defaults = GenOptions::default();
    let mut coa = table_9x9(DefuzzMethod::Coa);
    assert_eq!(
        resolution(&table_9x9(DefuzzMethod::Cog), None),
        DEFAULT_RESOLUTION
    );
    assert_eq!(resolution(&coa, None), COA_RESOLUTION);
    // One sample of COA is under 0.1 % of the range only from 1000 samples on.
    const { assert!(COA_RESOLUTION >= 1000 && DEFAULT_RESOLUTION < 1000) };
    coa.options.resolution = Some(64);
    assert_eq!(resolution(&coa, None), 64);
    assert_eq!(resolution(&coa, Some(48)), 48);
    let tables = super::fixed::build(&table_9x9(DefuzzMethod::Coa), None, &defaults).unwrap();
    assert_eq!(tables.resolution, COA_RESOLUTION);
    assert_eq!(tables.outputs[0].samples, COA_RESOLUTION as u16);
}

#[test]
fn discontinuous_defuzzifiers() {
    for m in [
        DefuzzMethod::Coa,
        DefuzzMethod::Lm,
        DefuzzMethod::Rm,
        DefuzzMethod::Mm,
    ] {
        let err = max_error(&table_9x9(m), &GenOptions::default(), 101);
        eprintln!("{m:?}: {err:?}");
    }
}

/// A block whose COGS output equals μ of `shape` on its input.
pub(crate) fn probe(shape: Shape, min: f64, max: f64) -> FunctionBlock {
    let mut b = B::new("probe");
    let x = b.input("x", min, max);
    let s = b.output("s", 0.0, 1.0, DefuzzMethod::Cogs, DefaultValue::Value(0.0));
    let t = b.term(x, "t", shape);
    let zero = b.term(s, "zero", Shape::Singleton { x: C(0.0) });
    let one = b.term(s, "one", Shape::Singleton { x: C(1.0) });
    let rules = vec![
        Rule {
            number: None,
            antecedent: is(&b.fb, x, t),
            consequents: vec![then(s, one, 1.0)],
        },
        Rule {
            number: None,
            antecedent: Antecedent::Is {
                var: x,
                term: t,
                hedges: vec![Hedge::Not],
            },
            consequents: vec![then(s, zero, 1.0)],
        },
    ];
    b.block(TNorm::Min, SNorm::Max, TNorm::Min, SNorm::Max, rules);
    b.fb
}

#[test]
fn smooth_input_shapes_are_tabulated_within_tolerance() {
    let shapes = [
        Shape::Cosine {
            center: C(-2.0),
            width: C(4.0),
        },
        Shape::Sigmoid {
            inflection: C(0.0),
            slope: C(2.0),
        },
        Shape::Gaussian {
            mean: C(1.0),
            sigma: C(0.7),
        },
        Shape::Bell {
            center: C(0.0),
            width: C(2.0),
            slope: C(2.0),
        },
    ];
    for shape in shapes {
        let fb = probe(shape.clone(), -5.0, 5.0);
        let mut fixed = FixedEngine::new(&fb, &GenOptions::default()).unwrap();
        let mut worst = 0.0f64;
        for i in 0..=2000 {
            let x = -5.0 + 10.0 * i as f64 / 2000.0;
            let mut a = [0.0];
            fixed.evaluate(&[x], &mut a);
            let m = crate::interp::membership(&shape, x, &[], 0, crate::ir::Semantics::Iec);
            worst = worst.max((a[0] - m).abs());
        }
        assert!(worst <= 2e-4, "{shape:?}: {worst}");
    }
}

#[test]
fn unsupported_constructs_are_diagnosed() {
    let mut fb = table_9x9(DefuzzMethod::Cog);
    fb.rule_blocks.get_mut(Handle::new(0)).and = Some(TNorm::EinsteinProd);
    // No ACCU (a jFuzzyLogic file: SUM there); the iec profile has none.
    fb.rule_blocks.get_mut(Handle::new(0)).accu = None;
    let t = fb.terms.get_mut(Handle::new(0));
    t.shape = Shape::Linear {
        coefficients: vec![1.0],
        constant: 0.0,
    };
    let err = FixedEngine::new(&fb, &GenOptions::default()).unwrap_err();
    let msgs: Vec<&str> = err.iter().map(|d| d.message.as_str()).collect();
    assert!(
        msgs.iter().any(|m| m.contains("AND : EinsteinProd")),
        "{msgs:?}"
    );
    assert!(
        msgs.iter()
            .any(|m| m.contains("Linear (Takagi-Sugeno) term `t0`")),
        "{msgs:?}"
    );
    // The profile's own error, with the generator's, at once.
    assert!(
        err.iter().any(|d| d.code == crate::resolve::codes::NO_ACCU),
        "{msgs:?}"
    );
    assert!(err.iter().all(|d| {
        [
            super::fixed::codes::UNSUPPORTED,
            crate::resolve::codes::NO_ACCU,
        ]
        .contains(&d.code)
    }));
}

#[test]
fn bad_options_are_diagnosed() {
    assert!(FixedType::parse("I16F15").is_err());
    assert!(FixedType::parse("F16").is_err());
    assert!(FixedType::parse("U64F0").is_err());
    assert_eq!(FixedType::parse("U8F8").unwrap().raw_type(), "u16");
    let fb = table_9x9(DefuzzMethod::Cog);
    let options = GenOptions {
        resolution: Some(0),
        ..Default::default()
    };
    let err = FixedEngine::new(&fb, &options).unwrap_err();
    assert_eq!(err[0].code, crate::resolve::codes::RESOLUTION);
    let options = GenOptions {
        resolution: Some(5000),
        ..Default::default()
    };
    let err = FixedEngine::new(&fb, &options).unwrap_err();
    assert_eq!(err[0].code, super::fixed::codes::BAD_OPTION);
    // [-1, 1] does not fit an unsigned type.
    let options = GenOptions {
        fixed: FixedType::parse("U8F8").unwrap(),
        ..Default::default()
    };
    let err = FixedEngine::new(&fb, &options).unwrap_err();
    assert_eq!(err[0].code, super::fixed::codes::RANGE);
}

#[test]
fn default_and_nc_when_nothing_fires() {
    // Inputs outside every term: nothing fires.
    let mut fb = table_9x9(DefuzzMethod::Cog);
    fb.variables.get_mut(Handle::new(0)).terms.truncate(1);
    let mut fixed = FixedEngine::new(&fb, &GenOptions::default()).unwrap();
    let mut out = [0.0];
    fixed.evaluate(&[0.9, 0.0], &mut out);
    assert_eq!(out[0], 0.0);
    let d = fb
        .variables
        .get_mut(Handle::new(2))
        .defuzz
        .as_mut()
        .unwrap();
    d.default = DefaultValue::Nc;
    let mut fixed = FixedEngine::new(&fb, &GenOptions::default()).unwrap();
    fixed.evaluate(&[-1.0, -1.0], &mut out);
    let fired = out[0];
    assert!(fired.abs() > 0.1, "{fired}");
    fixed.evaluate(&[0.9, 0.0], &mut out);
    assert_eq!(out[0], fired, "NC keeps the previous value");
}
