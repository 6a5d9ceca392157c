//! Engine tests on hand-built IR (independent of the front end).

use super::*;
use crate::ir::{
    Antecedent, Arena, Consequent, Defuzz, FunctionBlock, Handle, Options, Rule, RuleBlock, Term,
    Value::Const as C, VarKind, Variable,
};

/// A tiny builder: inputs and outputs with triangle/singleton terms, one rule block.
struct B {
    fb: FunctionBlock,
}

impl B {
    fn new() -> Self {
        Self {
            fb: FunctionBlock {
                name: "t".into(),
                variables: Arena::default(),
                terms: Arena::default(),
                rule_blocks: Arena::default(),
                options: Options::default(),
            },
        }
    }
    fn var(
        &mut self,
        name: &str,
        kind: VarKind,
        range: (f64, f64),
        defuzz: Option<Defuzz>,
    ) -> Handle<Variable> {
        self.fb.variables.push(Variable {
            name: name.into(),
            kind,
            range: Some(Range {
                min: range.0,
                max: range.1,
            }),
            terms: Vec::new(),
            enabled: true,
            defuzz,
            lock_range: false,
        })
    }
    fn term(&mut self, var: Handle<Variable>, name: &str, shape: Shape) -> Handle<Term> {
        let h = self.fb.terms.push(Term {
            name: name.into(),
            variable: var,
            shape,
            height: 1.0,
        });
        self.fb.variables.get_mut(var).terms.push(h);
        h
    }
    fn block(&mut self, accu: Option<SNorm>, rules: Vec<Rule>) {
        self.fb.rule_blocks.push(RuleBlock {
            name: Some("rb".into()),
            and: Some(TNorm::Min),
            or: Some(SNorm::Max),
            act: Some(TNorm::Min),
            accu,
            enabled: true,
            activation: ir::Activation::General,
            rules,
        });
    }
}

fn tri(a: f64, b: f64, c: f64) -> Shape {
    Shape::Triangle {
        a: C(a),
        b: C(b),
        c: C(c),
    }
}

fn is(var: Handle<Variable>, term: Handle<Term>) -> Antecedent {
    Antecedent::Is {
        var,
        term,
        hedges: vec![],
    }
}

fn rule(ante: Antecedent, var: Handle<Variable>, term: Handle<Term>) -> Rule {
    Rule {
        number: None,
        antecedent: ante,
        consequents: vec![Consequent {
            var,
            term,
            hedges: vec![],
            complement: false,
            weight: 1.0,
        }],
    }
}

fn defuzz(method: DefuzzMethod, default: DefaultValue) -> Option<Defuzz> {
    Some(Defuzz {
        method: Some(method),
        default,
        accu: None,
        lock_previous: false,
        lock_range: false,
        resolution: None,
    })
}

/// in ∈ [0, 10] with low/high; out ∈ [0, 10] with low/high triangles; two rules.
fn mamdani(method: DefuzzMethod, default: DefaultValue) -> FunctionBlock {
    let mut b = B::new();
    let i = b.var("in", VarKind::Input, (0.0, 10.0), None);
    let o = b.var("out", VarKind::Output, (0.0, 10.0), defuzz(method, default));
    let il = b.term(i, "low", tri(0.0, 0.0, 5.0));
    let ih = b.term(i, "high", tri(5.0, 10.0, 10.0));
    let ol = b.term(o, "low", tri(0.0, 2.5, 5.0));
    let oh = b.term(o, "high", tri(5.0, 7.5, 10.0));
    b.block(
        Some(SNorm::Max),
        vec![rule(is(i, il), o, ol), rule(is(i, ih), o, oh)],
    );
    b.fb
}

fn eval1(e: &mut Engine, x: f64) -> f64 {
    let mut out = [0.0];
    e.evaluate(&[x], &mut out);
    out[0]
}

fn opts(semantics: Semantics) -> EngineOptions {
    EngineOptions {
        semantics,
        resolution: None,
    }
}

/// Straightforward reference COG: every sample, every rule, no tables or support skipping.
fn reference_cog(fb: &FunctionBlock, x: f64, midpoints: bool, n: usize) -> f64 {
    let out = fb.outputs().next().unwrap().1;
    let r = out.range.unwrap();
    let step = (r.max - r.min) / n as f64;
    let rb = &fb.rule_blocks.as_slice()[0];
    let degrees: Vec<(f64, &Shape)> = rb
        .rules
        .iter()
        .map(|rule| {
            let Antecedent::Is { term, .. } = &rule.antecedent else {
                unreachable!()
            };
            let d = membership(&fb.terms[*term].shape, x, &[], 0, Semantics::Fuzzylite);
            (d, &fb.terms[rule.consequents[0].term].shape)
        })
        .collect();
    let (mut s, mut ws) = (0.0, 0.0);
    let mut xa = r.min;
    for i in 0..n {
        let xi = if midpoints {
            r.min + (i as f64 + 0.5) * step
        } else {
            xa
        };
        let mut y = 0.0f64;
        for (d, shape) in &degrees {
            y = y.max(d.min(membership(shape, xi, &[], 0, Semantics::Fuzzylite)));
        }
        s += y;
        ws += xi * y;
        xa += step;
    }
    ws / s
}

#[test]
fn cog_equals_a_naive_reference_bit_for_bit() {
    let fb = mamdani(DefuzzMethod::Cog, DefaultValue::Value(5.0));
    let mut e = Engine::new(&fb, &opts(Semantics::Iec)).unwrap();
    for k in 0..=100 {
        let x = k as f64 / 10.0;
        let y = eval1(&mut e, x);
        let r = reference_cog(&fb, x, true, 1000);
        if r.is_nan() {
            assert_eq!(y, 5.0, "nothing fired at x = {x}: DEFAULT");
        } else {
            assert_eq!(y.to_bits(), r.to_bits(), "x = {x}: {y} vs {r}");
        }
    }
}

#[test]
fn jfuzzylogic_samples_from_the_left_end_with_an_accumulated_step() {
    let fb = mamdani(DefuzzMethod::Cog, DefaultValue::Value(5.0));
    // jFuzzyLogic's triangle differs from fuzzylite's only on the falling edge; use inputs where
    // the degrees coincide and compare the sampling scheme.
    let mut e = Engine::new(&fb, &opts(Semantics::Jfuzzylogic)).unwrap();
    let y = eval1(&mut e, 2.0);
    let r = reference_cog(&fb, 2.0, false, 1000);
    assert!((y - r).abs() < 1e-12, "{y} vs {r}");
    let mut iec = Engine::new(&fb, &opts(Semantics::Iec)).unwrap();
    assert_ne!(eval1(&mut iec, 2.0), y);
}

#[test]
fn symmetric_cases_give_the_centre() {
    for m in [DefuzzMethod::Cog, DefuzzMethod::Coa, DefuzzMethod::Mm] {
        let fb = mamdani(m, DefaultValue::Value(5.0));
        let mut e = Engine::new(&fb, &opts(Semantics::Iec)).unwrap();
        // Only `low` fires fully at x = 0: centre of the low triangle.
        let y = eval1(&mut e, 0.0);
        assert!((y - 2.5).abs() < 0.006, "{m:?}: {y}");
    }
    let fb = mamdani(DefuzzMethod::Lm, DefaultValue::Value(5.0));
    let mut e = Engine::new(&fb, &opts(Semantics::Iec)).unwrap();
    // x = 2.5: low fires at 0.5 → plateau [1.25, 3.75] clipped; LM = its left end.
    let y = eval1(&mut e, 2.5);
    assert!((y - 1.25).abs() < 0.01, "{y}");
    let fb = mamdani(DefuzzMethod::Rm, DefaultValue::Value(5.0));
    let mut e = Engine::new(&fb, &opts(Semantics::Iec)).unwrap();
    let y = eval1(&mut e, 2.5);
    assert!((y - 3.75).abs() < 0.01, "{y}");
}

/// A block where nothing fires in the middle: in has terms only near the ends.
fn gappy(default: DefaultValue) -> FunctionBlock {
    let mut b = B::new();
    let i = b.var("in", VarKind::Input, (0.0, 10.0), None);
    let o = b.var(
        "out",
        VarKind::Output,
        (0.0, 10.0),
        defuzz(DefuzzMethod::Cog, default),
    );
    let il = b.term(i, "low", tri(0.0, 0.0, 2.0));
    let ih = b.term(i, "high", tri(8.0, 10.0, 10.0));
    let ol = b.term(o, "low", tri(0.0, 2.5, 5.0));
    let oh = b.term(o, "high", tri(5.0, 7.5, 10.0));
    b.block(
        Some(SNorm::Max),
        vec![rule(is(i, il), o, ol), rule(is(i, ih), o, oh)],
    );
    b.fb
}

#[test]
fn default_value_when_nothing_fires() {
    let mut e = Engine::new(&gappy(DefaultValue::Value(4.0)), &opts(Semantics::Iec)).unwrap();
    assert_eq!(eval1(&mut e, 5.0), 4.0);
    let mut e = Engine::new(
        &gappy(DefaultValue::Value(4.0)),
        &opts(Semantics::Jfuzzylogic),
    )
    .unwrap();
    assert_eq!(eval1(&mut e, 5.0), 4.0);
}

#[test]
fn nc_keeps_the_previous_value_and_reset_forgets_it() {
    for default in [DefaultValue::Nc, DefaultValue::Missing] {
        let mut e = Engine::new(&gappy(default), &opts(Semantics::Iec)).unwrap();
        assert_eq!(
            eval1(&mut e, 5.0),
            0.0,
            "IEC initial value before anything fired"
        );
        let fired = eval1(&mut e, 0.0);
        assert!((fired - 2.5).abs() < 1e-9);
        assert_eq!(eval1(&mut e, 5.0), fired);
        assert_eq!(eval1(&mut e, 5.0), fired);
        e.reset();
        assert_eq!(eval1(&mut e, 5.0), 0.0);
    }
    let mut e = Engine::new(&gappy(DefaultValue::Nc), &opts(Semantics::Jfuzzylogic)).unwrap();
    assert!(eval1(&mut e, 5.0).is_nan(), "jFuzzyLogic starts from NaN");
    let fired = eval1(&mut e, 0.0);
    assert_eq!(eval1(&mut e, 5.0), fired);
}

#[test]
fn fuzzylite_gives_nan_or_locks_previous() {
    let mut e = Engine::new(&gappy(DefaultValue::Missing), &opts(Semantics::Fuzzylite)).unwrap();
    assert!(eval1(&mut e, 5.0).is_nan());
    let mut fb = gappy(DefaultValue::Missing);
    let out = fb.variable("out").unwrap();
    fb.variables
        .get_mut(out)
        .defuzz
        .as_mut()
        .unwrap()
        .lock_previous = true;
    let mut e = Engine::new(&fb, &opts(Semantics::Fuzzylite)).unwrap();
    let fired = eval1(&mut e, 0.0);
    assert_eq!(eval1(&mut e, 5.0), fired);
}

#[test]
fn nan_and_infinite_inputs_are_documented_not_panics() {
    for sem in [Semantics::Iec, Semantics::Jfuzzylogic, Semantics::Fuzzylite] {
        let mut e = Engine::new(
            &mamdani(DefuzzMethod::Cog, DefaultValue::Value(5.0)),
            &opts(sem),
        )
        .unwrap();
        let first = eval1(&mut e, 0.0);
        let nan = eval1(&mut e, f64::NAN);
        match sem {
            // iec: NaN fires nothing → DEFAULT.
            Semantics::Iec => assert_eq!(nan, 5.0),
            // jFuzzyLogic: the NaN result is not assigned: the output keeps DEFAULT.
            Semantics::Jfuzzylogic => assert_eq!(nan, 5.0),
            // fuzzylite: NaN propagates, DEFAULT replaces it.
            Semantics::Fuzzylite => assert_eq!(nan, 5.0),
            Semantics::Matlab | Semantics::Octave => unreachable!("not in this loop"),
        }
        let _ = first;
        let pinf = eval1(&mut e, f64::INFINITY);
        let ninf = eval1(&mut e, f64::NEG_INFINITY);
        if sem == Semantics::Iec {
            // Clamped into RANGE: the same as the range ends.
            assert_eq!(pinf, eval1(&mut e, 10.0));
            assert_eq!(ninf, eval1(&mut e, 0.0));
        } else {
            assert!(!pinf.is_nan() && !ninf.is_nan());
        }
    }
}

#[test]
fn iec_clamps_out_of_range_inputs_peers_do_not() {
    let fb = mamdani(DefuzzMethod::Cog, DefaultValue::Value(5.0));
    let mut e = Engine::new(&fb, &opts(Semantics::Iec)).unwrap();
    assert_eq!(eval1(&mut e, 12.0), eval1(&mut e, 10.0));
    let mut e = Engine::new(&fb, &opts(Semantics::Fuzzylite)).unwrap();
    // Outside the input terms: nothing fires, fuzzylite gives DEFAULT (5).
    assert_eq!(eval1(&mut e, 12.0), 5.0);
}

#[test]
fn missing_accu_is_an_error_in_iec_and_sum_in_jfuzzylogic() {
    let mut fb = mamdani(DefuzzMethod::Cog, DefaultValue::Value(5.0));
    fb.rule_blocks.get_mut(Handle::new(0)).accu = None;
    let err = Engine::new(&fb, &opts(Semantics::Iec)).unwrap_err();
    assert_eq!(err.len(), 1, "{err:?}");
    assert_eq!(err[0].code, "E0609");
    assert!(err[0].message.contains("ACCU"));
    let d: crate::diag::Diagnostic = err[0].clone().into();
    assert!(d.is_error());
    assert!(Engine::new(&fb, &opts(Semantics::Jfuzzylogic)).is_ok());
}

#[test]
fn missing_range_is_an_error_for_integral_outputs_in_iec() {
    let mut fb = mamdani(DefuzzMethod::Cog, DefaultValue::Value(5.0));
    let out = fb.variable("out").unwrap();
    fb.variables.get_mut(out).range = None;
    let err = Engine::new(&fb, &opts(Semantics::Iec)).unwrap_err();
    assert_eq!(err[0].code, "E0605");
    // jFuzzyLogic estimates [0, 10] from the triangles: same as with the RANGE.
    let mut a = Engine::new(&fb, &opts(Semantics::Jfuzzylogic)).unwrap();
    let mut b = Engine::new(
        &mamdani(DefuzzMethod::Cog, DefaultValue::Value(5.0)),
        &opts(Semantics::Jfuzzylogic),
    )
    .unwrap();
    assert_eq!(eval1(&mut a, 3.0), eval1(&mut b, 3.0));
    // fuzzylite: (-inf, inf) → NaN, then DEFAULT.
    let mut c = Engine::new(&fb, &opts(Semantics::Fuzzylite)).unwrap();
    assert_eq!(eval1(&mut c, 3.0), 5.0);
}

#[test]
fn missing_method_is_cog_in_jfuzzylogic_and_an_error_elsewhere() {
    let mut fb = mamdani(DefuzzMethod::Cog, DefaultValue::Value(5.0));
    let out = fb.variable("out").unwrap();
    fb.variables.get_mut(out).defuzz.as_mut().unwrap().method = None;
    for sem in [Semantics::Iec, Semantics::Fuzzylite] {
        let err = Engine::new(&fb, &opts(sem)).unwrap_err();
        assert_eq!(err[0].code, "E0602", "{sem:?}");
    }
    let mut a = Engine::new(&fb, &opts(Semantics::Jfuzzylogic)).unwrap();
    let mut b = Engine::new(
        &mamdani(DefuzzMethod::Cog, DefaultValue::Value(5.0)),
        &opts(Semantics::Jfuzzylogic),
    )
    .unwrap();
    for x in [0.0, 3.0, 7.5] {
        assert_eq!(eval1(&mut a, x).to_bits(), eval1(&mut b, x).to_bits());
    }
}

/// Singletons at 0 and 10 with COGS.
fn sugeno() -> FunctionBlock {
    let mut b = B::new();
    let i = b.var("in", VarKind::Input, (0.0, 10.0), None);
    let o = b.var(
        "out",
        VarKind::Output,
        (0.0, 10.0),
        defuzz(DefuzzMethod::Cogs, DefaultValue::Value(-1.0)),
    );
    let il = b.term(i, "low", tri(0.0, 0.0, 10.0));
    let ih = b.term(i, "high", tri(0.0, 10.0, 10.0));
    let ol = b.term(o, "zero", Shape::Singleton { x: C(0.0) });
    let oh = b.term(o, "ten", Shape::Singleton { x: C(10.0) });
    b.block(
        Some(SNorm::Max),
        vec![rule(is(i, il), o, ol), rule(is(i, ih), o, oh)],
    );
    b.fb
}

#[test]
fn cogs_is_the_weighted_average_of_singletons() {
    for sem in [Semantics::Iec, Semantics::Jfuzzylogic, Semantics::Fuzzylite] {
        let mut e = Engine::new(&sugeno(), &opts(sem)).unwrap();
        for k in 0..=10 {
            let x = k as f64;
            let y = eval1(&mut e, x);
            assert!((y - x).abs() < 1e-12, "{sem:?} {x} → {y}");
        }
    }
}

#[test]
fn weights_hedges_and_not() {
    let mut fb = sugeno();
    {
        let rb = fb.rule_blocks.get_mut(Handle::new(0));
        rb.rules[1].consequents[0].weight = 0.5;
        let Antecedent::Is { hedges, .. } = &mut rb.rules[0].antecedent else {
            unreachable!()
        };
        hedges.push(Hedge::Very);
    }
    let mut e = Engine::new(&fb, &opts(Semantics::Iec)).unwrap();
    // x = 5: low = 0.5 → very 0.25; high = 0.5 × 0.5 = 0.25 → average of 0 and 10.
    assert!((eval1(&mut e, 5.0) - 5.0).abs() < 1e-12);
    let mut t = Trace::new(&e);
    let mut out = [0.0];
    e.evaluate_traced(&[5.0], &mut out, &mut t);
    assert_eq!(t.rule_degrees, vec![0.25, 0.5]);
    assert_eq!(t.term_activations, vec![0.25, 0.25]);
    assert_eq!(e.rule_names(), ["rb.#1", "rb.#2"]);
    assert_eq!(e.output_term_names(), ["out.zero", "out.ten"]);

    let mut fb = sugeno();
    {
        let rb = fb.rule_blocks.get_mut(Handle::new(0));
        let a = rb.rules[0].antecedent.clone();
        rb.rules[0].antecedent = Antecedent::Not { arg: Box::new(a) };
    }
    let mut e = Engine::new(&fb, &opts(Semantics::Iec)).unwrap();
    // x = 2: NOT low = 0.2, high = 0.2 → 5.
    assert!((eval1(&mut e, 2.0) - 5.0).abs() < 1e-12);
}

#[test]
fn and_or_use_the_block_operators() {
    let mut b = B::new();
    let i = b.var("a", VarKind::Input, (0.0, 1.0), None);
    let j = b.var("b", VarKind::Input, (0.0, 1.0), None);
    let o = b.var(
        "out",
        VarKind::Output,
        (0.0, 10.0),
        defuzz(DefuzzMethod::Cogs, DefaultValue::Value(0.0)),
    );
    let ia = b.term(i, "hi", tri(0.0, 1.0, 1.0));
    let jb = b.term(j, "hi", tri(0.0, 1.0, 1.0));
    let ten = b.term(o, "ten", Shape::Singleton { x: C(10.0) });
    let zero = b.term(o, "zero", Shape::Singleton { x: C(0.0) });
    let and = Antecedent::And {
        lhs: Box::new(is(i, ia)),
        rhs: Box::new(is(j, jb)),
    };
    let or = Antecedent::Or {
        lhs: Box::new(is(i, ia)),
        rhs: Box::new(is(j, jb)),
    };
    b.block(Some(SNorm::Max), vec![rule(and, o, ten), rule(or, o, zero)]);
    let fb = b.fb;
    let mut e = Engine::new(&fb, &opts(Semantics::Iec)).unwrap();
    let mut t = Trace::new(&e);
    let mut out = [0.0];
    e.evaluate_traced(&[0.25, 0.75], &mut out, &mut t);
    assert_eq!(t.rule_degrees, vec![0.25, 0.75]);
    let mut fb2 = fb.clone();
    {
        let rb = fb2.rule_blocks.get_mut(Handle::new(0));
        rb.and = Some(TNorm::Prod);
        rb.or = Some(SNorm::ProbSum);
    }
    let mut e = Engine::new(&fb2, &opts(Semantics::Iec)).unwrap();
    e.evaluate_traced(&[0.5, 0.5], &mut out, &mut t);
    assert_eq!(t.rule_degrees, vec![0.25, 0.75]);
    // fuzzylite needs the operators it uses.
    let mut fb3 = fb.clone();
    fb3.rule_blocks.get_mut(Handle::new(0)).and = None;
    let err = Engine::new(&fb3, &opts(Semantics::Fuzzylite)).unwrap_err();
    assert_eq!(err[0].code, "E0606");
    assert!(Engine::new(&fb3, &opts(Semantics::Iec)).is_ok());
}

#[test]
fn output_used_in_a_later_rule_block() {
    // Block 1: in → mid; block 2: mid IS high → out.
    let mut b = B::new();
    let i = b.var("in", VarKind::Input, (0.0, 1.0), None);
    let m = b.var(
        "mid",
        VarKind::Output,
        (0.0, 1.0),
        defuzz(DefuzzMethod::Cogs, DefaultValue::Value(0.0)),
    );
    let o = b.var(
        "out",
        VarKind::Output,
        (0.0, 10.0),
        defuzz(DefuzzMethod::Cogs, DefaultValue::Value(0.0)),
    );
    let ih = b.term(i, "hi", tri(0.0, 1.0, 1.0));
    let mh = b.term(m, "hi", Shape::Singleton { x: C(1.0) });
    let ot = b.term(o, "ten", Shape::Singleton { x: C(10.0) });
    b.block(Some(SNorm::Max), vec![rule(is(i, ih), m, mh)]);
    b.block(Some(SNorm::Max), vec![rule(is(m, mh), o, ot)]);
    let fb = b.fb;
    let mut e = Engine::new(&fb, &opts(Semantics::Iec)).unwrap();
    let mut t = Trace::new(&e);
    let mut out = [0.0; 2];
    e.evaluate_traced(&[0.4], &mut out, &mut t);
    // iec: the condition sees mid's activation (0.4) in this evaluation.
    assert_eq!(t.rule_degrees, vec![0.4, 0.4]);
    assert_eq!(out, [1.0, 10.0]);
}

#[test]
fn batch_equals_row_by_row() {
    let fb = gappy(DefaultValue::Nc);
    let rows = [0.0, 5.0, 9.0, 5.0, 1.0];
    let mut a = Engine::new(&fb, &opts(Semantics::Iec)).unwrap();
    let mut out = [0.0; 5];
    a.evaluate_batch(&rows, &mut out);
    let mut b = Engine::new(&fb, &opts(Semantics::Iec)).unwrap();
    for (k, x) in rows.iter().enumerate() {
        assert_eq!(eval1(&mut b, *x).to_bits(), out[k].to_bits());
    }
    assert_eq!(out[1], out[0], "NC carried across rows");
}

#[test]
fn resolution_option_changes_the_sampling() {
    let fb = mamdani(DefuzzMethod::Cog, DefaultValue::Value(5.0));
    let mut e = Engine::new(
        &fb,
        &EngineOptions {
            semantics: Semantics::Iec,
            resolution: Some(10),
        },
    )
    .unwrap();
    let y = eval1(&mut e, 3.0);
    assert_eq!(y.to_bits(), reference_cog(&fb, 3.0, true, 10).to_bits());
    assert!(
        Engine::new(
            &fb,
            &EngineOptions {
                semantics: Semantics::Iec,
                resolution: Some(0),
            },
        )
        .is_err()
    );
}

#[test]
fn takagi_sugeno_linear_and_tsukamoto() {
    let mut b = B::new();
    let i = b.var("in", VarKind::Input, (0.0, 1.0), None);
    let o = b.var(
        "out",
        VarKind::Output,
        (0.0, 10.0),
        defuzz(DefuzzMethod::Cogs, DefaultValue::Missing),
    );
    let ih = b.term(i, "hi", tri(0.0, 1.0, 1.0));
    let lin = b.term(
        o,
        "lin",
        Shape::Linear {
            coefficients: vec![2.0],
            constant: 1.0,
        },
    );
    b.block(Some(SNorm::Max), vec![rule(is(i, ih), o, lin)]);
    let mut e = Engine::new(&b.fb, &opts(Semantics::Fuzzylite)).unwrap();
    assert_eq!(eval1(&mut e, 0.5), 2.0);
    assert!(
        eval1(&mut e, 0.0).is_nan(),
        "fuzzylite: 0/0 without DEFAULT"
    );

    let mut b = B::new();
    let i = b.var("in", VarKind::Input, (0.0, 1.0), None);
    let o = b.var(
        "out",
        VarKind::Output,
        (0.0, 10.0),
        defuzz(DefuzzMethod::Cogs, DefaultValue::Missing),
    );
    let ih = b.term(i, "hi", tri(0.0, 1.0, 1.0));
    let ramp = b.term(
        o,
        "ramp",
        Shape::Ramp {
            start: 0.0,
            end: 10.0,
        },
    );
    b.block(Some(SNorm::Max), vec![rule(is(i, ih), o, ramp)]);
    let mut e = Engine::new(&b.fb, &opts(Semantics::Fuzzylite)).unwrap();
    assert_eq!(eval1(&mut e, 0.3), 3.0);
}

#[test]
fn every_operator_builds_and_evaluates_finitely() {
    let tnorms = [
        TNorm::Min,
        TNorm::Prod,
        TNorm::BoundedDiff,
        TNorm::DrasticProd,
        TNorm::NilpotentMin,
        TNorm::HamacherProd,
        TNorm::EinsteinProd,
    ];
    let snorms = [
        SNorm::Max,
        SNorm::ProbSum,
        SNorm::BoundedSum,
        SNorm::NormalizedSum,
        SNorm::DrasticSum,
        SNorm::NilpotentMax,
        SNorm::EinsteinSum,
        SNorm::HamacherSum,
        SNorm::Sum,
    ];
    for &act in &tnorms {
        for &accu in &snorms {
            let mut fb = mamdani(DefuzzMethod::Cog, DefaultValue::Value(5.0));
            let rb = fb.rule_blocks.get_mut(Handle::new(0));
            rb.act = Some(act);
            rb.accu = Some(accu);
            for sem in [Semantics::Iec, Semantics::Jfuzzylogic, Semantics::Fuzzylite] {
                let mut e = Engine::new(&fb, &opts(sem)).unwrap();
                for k in 0..=20 {
                    let y = eval1(&mut e, k as f64 / 2.0);
                    assert!(
                        y.is_finite() && (0.0..=10.0).contains(&y),
                        "{act:?} {accu:?} {sem:?}: {y}"
                    );
                }
            }
        }
    }
}

#[test]
fn support_skipping_is_exact_for_every_act_accu_pair() {
    // A reference engine without tables: Function-free but built with a Var parameter so that
    // nothing is tabulated, versus the tabulated engine.
    let fb = mamdani(DefuzzMethod::Cog, DefaultValue::Value(5.0));
    for act in [
        TNorm::Min,
        TNorm::Prod,
        TNorm::BoundedDiff,
        TNorm::HamacherProd,
    ] {
        for accu in [SNorm::Max, SNorm::Sum, SNorm::ProbSum, SNorm::NormalizedSum] {
            let mut fb = fb.clone();
            {
                let rb = fb.rule_blocks.get_mut(Handle::new(0));
                rb.act = Some(act);
                rb.accu = Some(accu);
            }
            let mut fast = Engine::new(&fb, &opts(Semantics::Iec)).unwrap();
            let mut slow = fast.clone();
            for t in &mut slow.terms {
                t.table = None;
            }
            for k in 0..=40 {
                let x = k as f64 / 4.0;
                assert_eq!(eval1(&mut fast, x).to_bits(), eval1(&mut slow, x).to_bits());
            }
        }
    }
}

#[test]
fn sparse_rule_evaluation_equals_dense() {
    // A 3×3 table: AND of two inputs in every rule, COG and COGS outputs.
    for method in [DefuzzMethod::Cog, DefuzzMethod::Cogs] {
        let mut b = B::new();
        let x = b.var("x", VarKind::Input, (0.0, 1.0), None);
        let y = b.var("y", VarKind::Input, (0.0, 1.0), None);
        let o = b.var(
            "o",
            VarKind::Output,
            (0.0, 1.0),
            defuzz(method, DefaultValue::Nc),
        );
        // 5×5: large enough for sparse evaluation (SPARSE_MIN_RULES).
        let xt: Vec<_> = (0..5)
            .map(|k| {
                b.term(
                    x,
                    &format!("x{k}"),
                    tri(k as f64 / 4.0 - 0.25, k as f64 / 4.0, k as f64 / 4.0 + 0.25),
                )
            })
            .collect();
        let yt: Vec<_> = (0..5)
            .map(|k| {
                b.term(
                    y,
                    &format!("y{k}"),
                    tri(k as f64 / 4.0 - 0.25, k as f64 / 4.0, k as f64 / 4.0 + 0.25),
                )
            })
            .collect();
        let ot: Vec<_> = (0..9)
            .map(|k| {
                let c = k as f64 / 8.0;
                let shape = if method == DefuzzMethod::Cogs {
                    Shape::Singleton { x: C(c) }
                } else {
                    tri(c - 0.125, c, c + 0.125)
                };
                b.term(o, &format!("o{k}"), shape)
            })
            .collect();
        let mut rules = Vec::new();
        for i in 0..5 {
            for j in 0..5 {
                let ante = Antecedent::And {
                    lhs: Box::new(is(x, xt[i])),
                    rhs: Box::new(is(y, yt[j])),
                };
                rules.push(rule(ante, o, ot[i + j]));
            }
        }
        b.block(Some(SNorm::Sum), rules);
        for sem in [Semantics::Iec, Semantics::Jfuzzylogic, Semantics::Fuzzylite] {
            let mut sparse = Engine::new(&b.fb, &opts(sem)).unwrap();
            assert!(sparse.blocks[0].sparse);
            let mut dense = sparse.clone();
            dense.blocks[0].sparse = false;
            let (mut ts, mut td) = (Trace::new(&sparse), Trace::new(&dense));
            let (mut os, mut od) = ([0.0], [0.0]);
            for i in 0..=20 {
                for j in 0..=20 {
                    let row = [i as f64 / 20.0, j as f64 / 20.0];
                    sparse.evaluate_traced(&row, &mut os, &mut ts);
                    dense.evaluate_traced(&row, &mut od, &mut td);
                    assert_eq!(os[0].to_bits(), od[0].to_bits(), "{sem:?} {row:?}");
                    assert_eq!(ts, td);
                }
            }
        }
    }
}

#[test]
fn kern_matches_membership() {
    use super::kern::Kern;
    let inf = f64::INFINITY;
    let shapes = [
        tri(0.1, 0.4, 0.7),
        tri(-inf, 0.2, 0.6),
        tri(0.3, 0.5, inf),
        tri(0.5, 0.5, 0.5),
        Shape::Trapezoid {
            a: C(0.1),
            b: C(0.3),
            c: C(0.6),
            d: C(0.9),
        },
        Shape::Trapezoid {
            a: C(-inf),
            b: C(0.2),
            c: C(0.4),
            d: C(inf),
        },
        Shape::Gaussian {
            mean: C(0.37),
            sigma: C(0.11),
        },
        Shape::Bell {
            center: C(0.4),
            width: C(0.2),
            slope: C(2.7),
        },
        Shape::Sigmoid {
            inflection: C(0.5),
            slope: C(-13.0),
        },
        Shape::PiShape {
            bottom_left: 0.1,
            top_left: 0.3,
            top_right: 0.3,
            bottom_right: 0.7,
        },
        Shape::SShape {
            start: 0.2,
            end: 0.6,
        },
        Shape::ZShape {
            start: 0.2,
            end: 0.6,
        },
        Shape::GaussianProduct {
            mean1: 0.3,
            sigma1: 0.1,
            mean2: 0.6,
            sigma2: 0.05,
        },
        Shape::Ramp {
            start: 0.2,
            end: 0.7,
        },
        Shape::Ramp {
            start: 0.7,
            end: 0.2,
        },
        Shape::Ramp {
            start: -inf,
            end: 0.4,
        },
        Shape::Ramp {
            start: 0.4,
            end: inf,
        },
    ];
    let mut xs: Vec<f64> = (0..=2000).map(|i| -0.5 + i as f64 / 1000.0).collect();
    xs.extend([0.1, 0.4, 0.7, 0.3, 0.6, 0.9, inf, -inf, f64::NAN, 0.0, -0.0]);
    for shape in &shapes {
        for sem in [Semantics::Iec, Semantics::Fuzzylite] {
            let k = Kern::compile(shape, sem);
            assert_ne!(k, Kern::Generic, "{shape:?}");
            for &x in &xs {
                let (a, b) = (k.eval(x), membership(shape, x, &[], 0, sem));
                assert!(
                    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                    "{shape:?} at {x}: {a} vs {b}"
                );
            }
        }
        assert_eq!(Kern::compile(shape, Semantics::Jfuzzylogic), Kern::Generic);
    }
}

/// An FCL fixture through the front end; a fixture that does not compile is a test bug.
fn compile_fixture(name: &str, text: &str) -> crate::front::Checked {
    let source = crate::diag::SourceFile {
        name: name.into(),
        text: text.into(),
    };
    crate::front::compile(&source, &crate::front::FrontOptions::default())
        .unwrap_or_else(|d| panic!("{text}\n{d:?}"))
}

/// Evaluates `fast` (on the weighted fast path) and the same engine on the general path over
/// a grid 10 % beyond every input's range, then ±inf and NaN rows, in sequence (so LOCK /
/// previous-value state is compared too), and asserts bit equality of outputs, rule degrees
/// and output-term activations.
fn assert_fast_matches_general(block: &FunctionBlock, mut fast: Engine, name: &str) {
    assert!(fast.fast.is_some(), "{name}: not on the fast path");
    let mut general = fast.clone();
    general.fast = None;
    let ranges: Vec<(f64, f64)> = block
        .inputs()
        .map(|(_, v)| v.range.map_or((0.0, 1.0), |r| (r.min, r.max)))
        .collect();
    let n = ranges.len();
    let points = ((400f64).powf(1.0 / n.max(1) as f64) + 1e-9)
        .floor()
        .max(2.0) as usize;
    let rows = points.pow(n as u32);
    let no = fast.output_names().len();
    let (mut of, mut og) = (vec![0.0; no], vec![0.0; no]);
    let (mut tf, mut tg) = (Trace::new(&fast), Trace::new(&general));
    let mut row = vec![0.0; n];
    // Bit for bit, except that every NaN is one value: LLVM may commute an addition of two
    // NaNs, so which one's sign and payload survives is not part of the result.
    let bits = |v: &[f64]| {
        v.iter()
            .map(|d| if d.is_nan() { u64::MAX } else { d.to_bits() })
            .collect::<Vec<_>>()
    };
    // After the grid: ±∞, NaN, then inputs at and around `INPUT_BOUND` (each within it, but
    // not their sum, which the fast path tests), and far beyond it (finite).
    for r in 0..rows + 7 {
        let mut idx = r;
        for (k, &(lo, hi)) in ranges.iter().enumerate() {
            let i = idx % points;
            idx /= points;
            let span = hi - lo;
            row[k] = match r - rows.min(r) {
                0 if r < rows => lo - 0.1 * span + i as f64 * 1.2 * span / (points - 1) as f64,
                0 => f64::INFINITY,
                1 => f64::NEG_INFINITY,
                2 => f64::NAN,
                3 => INPUT_BOUND,
                4 if k % 2 == 0 => -INPUT_BOUND,
                4 => 0.75 * INPUT_BOUND,
                5 => 1.5 * INPUT_BOUND,
                _ => f64::MAX,
            };
        }
        fast.evaluate_traced(&row, &mut of, &mut tf);
        general.evaluate_traced(&row, &mut og, &mut tg);
        assert_eq!(bits(&of), bits(&og), "{name} outputs at {row:?}");
        assert_eq!(
            bits(&tf.rule_degrees),
            bits(&tg.rule_degrees),
            "{name} rule degrees at {row:?}"
        );
        assert_eq!(
            bits(&tf.term_activations),
            bits(&tg.term_activations),
            "{name} term activations at {row:?}"
        );
    }
}

#[test]
fn fast_path_matches_general() {
    // Every corpus file the weighted fast path takes, against the general path.
    use crate::diag::SourceFile;
    use crate::front::{self, FrontOptions};
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/conformance");
    let mut files = Vec::new();
    let mut dirs = vec![root];
    while let Some(d) = dirs.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|x| x == "fcl") {
                files.push(p);
            }
        }
    }
    files.sort();
    let mut fast_files = 0;
    for path in &files {
        let source = SourceFile {
            name: path.display().to_string(),
            text: std::fs::read_to_string(path).unwrap(),
        };
        let Ok(checked) = front::compile(&source, &FrontOptions::default()) else {
            continue;
        };
        for block in &checked.module.blocks {
            // Under the file's peer profile and under `iec` (inputs clamped, NaN μ read as
            // 0, `fired`, `NC`).
            for sem in [Semantics::Fuzzylite, Semantics::Iec] {
                let Ok(fast) = Engine::new(block, &opts(sem)) else {
                    continue;
                };
                if fast.fast.is_none() {
                    continue;
                }
                fast_files += 1;
                assert_fast_matches_general(block, fast, &format!("{} ({sem:?})", path.display()));
            }
        }
    }
    // The 20 fuzzylite Takagi-Sugeno / Tsukamoto examples at least (and their copies), under
    // both profiles.
    assert!(fast_files >= 40, "{fast_files} blocks took the fast path");
}

#[test]
fn fast_path_matches_general_on_every_rule_form() {
    // What the corpus has little of: terms concluded by several rules (shared weights, with
    // ACCU), weighted and hedged conclusions, OR under MAX and under another S-norm, AND / OR
    // chains of three terms, NOT and hedged conditions (tree walks), shapes without a compiled
    // kernel, linear, constant and Tsukamoto terms, and LOCK.
    let text = r#"
FUNCTION_BLOCK forms
VAR_INPUT
  x: REAL;
  y: REAL;
END_VAR
VAR_OUTPUT
  u: REAL;
  v: REAL;
  w: REAL;
  z: REAL;
END_VAR
FUZZIFY x
  RANGE := (-1.000 .. 1.000);
  TERM neg := Triangle -inf -1.000 0.000;
  TERM zero := PiShape -0.600 -0.100 0.100 0.600;
  TERM pos := Trapezoid 0.000 0.500 1.000 inf;
  TERM wave := Cosine 0.000 1.000;
END_FUZZIFY
FUZZIFY y
  RANGE := (0.000 .. 10.000);
  TERM low := Gaussian 0.000 2.000;
  TERM mid := Bell 5.000 2.000 3.000;
  TERM high := SShape 5.000 10.000;
END_FUZZIFY
DEFUZZIFY u
  RANGE := (-10.000 .. 10.000);
  TERM a := Constant -5.000;
  TERM b := Linear 2.000 0.500 1.000;
  TERM c := Constant 7.500;
  METHOD : COGS;
  DEFAULT := nan;
END_DEFUZZIFY
DEFUZZIFY v
  RANGE := (0.000 .. 1.000);
  TERM lo := Ramp 1.000 0.000;
  TERM hi := Ramp 0.000 1.000;
  METHOD : COGS;
  DEFAULT := 0.500;
  LOCK : PREVIOUS, RANGE;
END_DEFUZZIFY
DEFUZZIFY w
  RANGE := (-1.000 .. 1.000);
  TERM n := Constant -1.000;
  TERM p := Constant 1.000;
  METHOD : WS;
  DEFAULT := nan;
END_DEFUZZIFY
DEFUZZIFY z
  RANGE := (-5.000 .. 5.000);
  TERM q := Constant 2.000;
  TERM r := Linear 0.500 -0.250 -3.000;
  METHOD : COGS;
  DEFAULT := nan;
END_DEFUZZIFY
RULEBLOCK first
  AND : MIN;
  OR : MAX;
  ACCU : ASUM;
  RULE 1 : if x is neg or y is low then u is a
  RULE 2 : if x is zero and y is mid then u is b
  RULE 3 : if x is pos then u is c
  RULE 4 : if x is not wave then u is a with 0.5
  RULE 5 : if x is very zero then u is b and v is hi
  RULE 6 : if y is somewhat high then v is lo
  RULE 7 : if x is pos then w is p
  RULE 8 : if x is neg then w is n
  RULE 9 : if x is neg and y is low and x is wave then z is q
  RULE 10 : if x is pos or y is mid or y is high then z is r
END_RULEBLOCK
RULEBLOCK second
  AND : PROD;
  OR : ASUM;
  RULE 1 : if x is neg or y is high then v is hi
  RULE 2 : if x is zero and y is low then w is n
  RULE 3 : if x is zero and y is mid and x is wave then u is c
END_RULEBLOCK
END_FUNCTION_BLOCK
"#;
    let checked = compile_fixture("forms.fcl", text);
    let block = &checked.module.blocks[0];
    let fast = Engine::new(block, &opts(Semantics::Fuzzylite)).unwrap();
    let plan = fast.fast.as_ref().expect("on the fast path");
    let (direct, shared) = fast::rule_split(plan);
    assert!(
        direct >= 3 && shared >= 4,
        "{direct} direct, {shared} shared"
    );
    assert_fast_matches_general(block, fast, "forms.fcl");
    // Under `iec` (where the Tsukamoto outputs are not weighted, so the block keeps the
    // general path) without them.
    let (u, w, z) = (
        text.find("DEFUZZIFY u").unwrap(),
        text.find("DEFUZZIFY w").unwrap(),
        text.find("RULEBLOCK first").unwrap(),
    );
    let v = text.find("DEFUZZIFY v").unwrap();
    let iec_text = format!(
        "{}{}{}",
        &text[..v].replace("  v: REAL;\n", ""),
        &text[w..z],
        text[z..]
            .lines()
            .filter(|l| !l.contains("v is"))
            .map(|l| format!("{l}\n"))
            .collect::<String>()
            .replace(
                "  OR : ASUM;\n  RULE",
                "  OR : ASUM;\n  ACCU : SUM;\n  RULE"
            )
    );
    let _ = u;
    let checked = compile_fixture("forms_iec.fcl", &iec_text);
    let block = &checked.module.blocks[0];
    let fast = Engine::new(block, &opts(Semantics::Iec)).unwrap();
    assert!(fast.fast.is_some(), "{iec_text}: not on the fast path");
    assert_fast_matches_general(block, fast, "forms.fcl (Iec)");
}

/// Tsukamoto outputs (every monotonic shape with literal parameters, shared and weighted
/// conclusions, direct rules with several conclusions, one of them on a condition tree) are
/// inverted by the fast path's compiled terms, bit for bit as the general path.
#[test]
fn fast_path_matches_general_on_tsukamoto_outputs() {
    let text = r#"
FUNCTION_BLOCK tsu
VAR_INPUT
  x: REAL;
END_VAR
VAR_OUTPUT
  ramps: REAL;
  shapes: REAL;
  rest: REAL;
  t1: REAL;
  t2: REAL;
END_VAR
FUZZIFY x
  RANGE := (-10.000 .. 10.000);
  TERM small := Triangle -20.000 -10.000 2.000;
  TERM medium := Gaussian 0.000 4.000;
  TERM large := Bell 10.000 5.000 3.000;
END_FUZZIFY
DEFUZZIFY ramps
  RANGE := (0.000 .. 1.000);
  TERM a := Ramp 0.000 0.250;
  TERM b := Ramp 0.600 0.400;
  TERM c := Concave 0.900 1.000;
  METHOD : COGS;
  DEFAULT := nan;
END_DEFUZZIFY
DEFUZZIFY shapes
  RANGE := (0.000 .. 1.000);
  TERM a := SShape 0.000 0.250;
  TERM b := ZShape 0.300 0.600;
  TERM c := Sigmoid 0.830 30.000;
  METHOD : WS;
  DEFAULT := 0.5;
END_DEFUZZIFY
DEFUZZIFY rest
  RANGE := (0.000 .. 1.000);
  TERM a := Concave 0.240 0.250;
  TERM b := Concave 0.500 0.400;
  TERM c := Sigmoid 0.500 -30.000;
  METHOD : COGS;
  DEFAULT := nan;
END_DEFUZZIFY
DEFUZZIFY t1
  RANGE := (0.000 .. 1.000);
  TERM p := Ramp 0.000 1.000;
  TERM q := ZShape 0.200 0.800;
  METHOD : COGS;
  DEFAULT := nan;
END_DEFUZZIFY
DEFUZZIFY t2
  RANGE := (0.000 .. 1.000);
  TERM p := SShape 0.100 0.900;
  TERM q := Concave 0.500 0.900;
  METHOD : WS;
  DEFAULT := nan;
END_DEFUZZIFY
RULEBLOCK rules
  AND : PROD;
  ACCU : SUM;
  RULE 1 : if x is small then ramps is a and shapes is a and rest is a
  RULE 2 : if x is medium then ramps is b and shapes is b and rest is b with 0.5
  RULE 3 : if x is large or x is medium then ramps is c and shapes is c and rest is c
  RULE 4 : if x is large then ramps is a and rest is very c
  RULE 5 : if (x is small or x is medium) and x is large then t1 is p and t2 is p
  RULE 6 : if x is medium then t1 is q and t2 is q
END_RULEBLOCK
END_FUNCTION_BLOCK
"#;
    let checked = compile_fixture("tsu.fcl", text);
    let block = &checked.module.blocks[0];
    let fast = Engine::new(block, &opts(Semantics::Fuzzylite)).unwrap();
    let plan = fast.fast.as_ref().expect("on the fast path");
    assert_eq!(fast::tsukamoto_split(plan), (5, false));
    assert_fast_matches_general(block, fast, "tsu.fcl");
}

/// A random weighted block in the fuzzylite dialect, drawn from `draws` (consumed in order,
/// wrapping): 1–3 inputs of 2–4 terms of every compiled kernel and a generic one, 1–2 outputs
/// of constant and linear terms or of Tsukamoto terms, 1–8 rules of 1–3 propositions (AND / OR chains, NOT, hedges),
/// 1–2 conclusions each (shared terms, weights, hedges), one of three operator sets.
fn random_weighted_block(draws: &[u32]) -> String {
    let mut k = 0;
    let mut next = |n: u32| {
        let v = draws[k % draws.len()] % n;
        k += 1;
        v
    };
    let n_in = 1 + next(3) as usize;
    let mut text = String::from("FUNCTION_BLOCK random\nVAR_INPUT\n");
    for i in 0..n_in {
        text += &format!("  x{i}: REAL;\n");
    }
    let n_out = 1 + next(2) as usize;
    text += "END_VAR\nVAR_OUTPUT\n";
    for o in 0..n_out {
        text += &format!("  y{o}: REAL;\n");
    }
    text += "END_VAR\n";
    let mut in_terms = Vec::new();
    for i in 0..n_in {
        let n = 2 + next(3);
        text += &format!("FUZZIFY x{i}\n  RANGE := (0.000 .. 10.000);\n");
        for j in 0..n {
            let c = 10.0 * f64::from(j) / f64::from(n - 1);
            let w = 10.0 / f64::from(n - 1) * (0.75 + 0.25 * f64::from(next(3)));
            let shape = match next(10) {
                0 => format!("Triangle {} {c} {}", c - w, c + w),
                1 => format!(
                    "Trapezoid {} {} {} {}",
                    c - w,
                    c - w / 3.0,
                    c + w / 3.0,
                    c + w
                ),
                2 => format!("Gaussian {c} {}", w / 2.0),
                3 => format!("Bell {c} {} {}", w / 2.0, 1 + next(3)),
                4 => format!(
                    "PiShape {} {} {} {}",
                    c - w,
                    c - w / 4.0,
                    c + w / 4.0,
                    c + w
                ),
                5 => format!("SShape {} {}", c - w, c + w),
                6 => format!("ZShape {} {}", c - w, c + w),
                7 => format!("Sigmoid {c} {}", if next(2) == 0 { 2.0 } else { -2.0 }),
                8 => match next(2) {
                    0 => format!("Ramp {} {}", c - w, c + w),
                    _ => format!("Ramp {} {}", c + w, c - w),
                },
                _ => format!("Cosine {c} {}", 2.0 * w),
            };
            // A term height below 1 now and then (fuzzylite's optional last parameter).
            let height = if next(3) == 0 { " 0.75" } else { "" };
            text += &format!("  TERM t{j} := {shape}{height};\n");
        }
        text += "END_FUZZIFY\n";
        in_terms.push(n);
    }
    let mut out_terms = Vec::new();
    for o in 0..n_out {
        let n = 2 + next(3);
        text += &format!("DEFUZZIFY y{o}\n  RANGE := (-50.000 .. 50.000);\n");
        // A Tsukamoto output: monotonic terms, inverted at their weight.
        let tsukamoto = next(3) == 0;
        for j in 0..n {
            let shape = if tsukamoto {
                let (lo, hi) = (f64::from(next(21)) - 10.0, f64::from(next(21)) + 15.0);
                let shape = match next(6) {
                    0 => format!("Ramp {lo} {hi}"),
                    1 => format!("Ramp {hi} {lo}"),
                    2 => format!("Sigmoid {lo} {}", if next(2) == 0 { 0.5 } else { -0.5 }),
                    3 => format!("SShape {lo} {hi}"),
                    4 => format!("ZShape {lo} {hi}"),
                    _ => format!("Concave {lo} {hi}"),
                };
                let height = if next(3) == 0 { " 0.6" } else { "" };
                format!("{shape}{height}")
            } else if next(2) == 0 {
                format!("Constant {}", f64::from(next(21)) - 10.0)
            } else {
                let coefficients: Vec<String> = (0..=n_in)
                    .map(|_| format!("{}", (f64::from(next(9)) - 4.0) / 2.0))
                    .collect();
                format!("Linear {}", coefficients.join(" "))
            };
            text += &format!("  TERM z{j} := {shape};\n");
        }
        let method = if next(2) == 0 { "COGS" } else { "WS" };
        text += &format!("  METHOD : {method};\n  DEFAULT := nan;\nEND_DEFUZZIFY\n");
        out_terms.push(n);
    }
    let (and, or, accu) = [
        ("MIN", "MAX", "MAX"),
        ("PROD", "ASUM", "SUM"),
        ("EPROD", "NSUM", "ASUM"),
    ][next(3) as usize];
    text += &format!("RULEBLOCK rules\n  AND : {and};\n  OR : {or};\n  ACCU : {accu};\n");
    for r in 0..1 + next(8) {
        let join = if next(2) == 0 { " and " } else { " or " };
        let props: Vec<String> = (0..1 + next(3))
            .map(|_| {
                let i = next(n_in as u32) as usize;
                let hedge = ["", "", "", "not ", "very ", "somewhat "][next(6) as usize];
                format!("x{i} is {hedge}t{}", next(in_terms[i]))
            })
            .collect();
        let cons: Vec<String> = (0..1 + next(2))
            .map(|_| {
                let o = next(n_out as u32) as usize;
                let hedge = ["", "", "", "very "][next(4) as usize];
                format!("y{o} is {hedge}z{}", next(out_terms[o]))
            })
            .collect();
        let weight = if next(4) == 0 { " with 0.5" } else { "" };
        text += &format!(
            "  RULE {} : if {} then {}{weight}\n",
            r + 1,
            props.join(join),
            cons.join(" and ")
        );
    }
    text + "END_RULEBLOCK\nEND_FUNCTION_BLOCK\n"
}

/// A random IEC 61131-7 block of the kind `random_iec_block`'s test needs (see there).
fn random_iec_block(draws: &[u32]) -> String {
    let mut k = 0;
    let mut next = |n: u32| {
        let v = draws[k % draws.len()] % n;
        k += 1;
        v
    };
    let n_in = 1 + next(3) as usize;
    let mut text = String::from("FUNCTION_BLOCK random\nVAR_INPUT\n");
    for i in 0..n_in {
        text += &format!("  x{i} : REAL;\n");
    }
    let n_out = 1 + next(2) as usize;
    text += "END_VAR\nVAR_OUTPUT\n";
    for o in 0..n_out {
        text += &format!("  y{o} : REAL;\n");
    }
    text += "END_VAR\n";
    let mut in_terms = Vec::new();
    for i in 0..n_in {
        let n = 2 + next(3);
        text += &format!("FUZZIFY x{i}\n  RANGE := (0 .. 10);\n");
        for j in 0..n {
            let n_points = 1 + next(5);
            let mut x = f64::from(next(4));
            let points: Vec<String> = (0..n_points)
                .map(|_| {
                    let y = [0.0, 1.0, 0.0, 1.0, 0.5, 0.25][next(6) as usize];
                    let p = format!("({x}, {y})");
                    // Equal x now and then (a step).
                    x += f64::from(next(4));
                    p
                })
                .collect();
            text += &format!("  TERM t{j} := {};\n", points.join(" "));
        }
        text += "END_FUZZIFY\n";
        in_terms.push(n);
    }
    let mut out_terms = Vec::new();
    for o in 0..n_out {
        let n = 2 + next(3);
        text += &format!("DEFUZZIFY y{o}\n  RANGE := (-50 .. 50);\n");
        for j in 0..n {
            text += &format!("  TERM z{j} := {};\n", f64::from(next(21)) - 10.0);
        }
        let default = if next(2) == 0 { "NC" } else { "7" };
        text += &format!("  METHOD : COGS;\n  DEFAULT := {default};\nEND_DEFUZZIFY\n");
        out_terms.push(n);
    }
    let (and, or, accu) = [
        ("MIN", "MAX", "MAX"),
        ("PROD", "ASUM", "SUM"),
        ("MIN", "MAX", "BSUM"),
    ][next(3) as usize];
    text +=
        &format!("RULEBLOCK rules\n  AND : {and};\n  OR : {or};\n  ACT : MIN;\n  ACCU : {accu};\n");
    for r in 0..1 + next(9) {
        let join = if next(2) == 0 { " AND " } else { " OR " };
        let props: Vec<String> = (0..1 + next(3))
            .map(|_| {
                let i = next(n_in as u32) as usize;
                let not = ["", "", "", "NOT "][next(4) as usize];
                format!("{not}x{i} IS t{}", next(in_terms[i]))
            })
            .collect();
        let o = next(n_out as u32) as usize;
        let weight = ["", "", " WITH 0.5", " WITH 0"][next(4) as usize];
        text += &format!(
            "  RULE {} : IF {} THEN y{o} IS z{}{weight};\n",
            r + 1,
            props.join(join),
            next(out_terms[o])
        );
    }
    text + "END_RULEBLOCK\nEND_FUNCTION_BLOCK\n"
}

/// The small IEC systems of `docs/speed.md` (`rules/`), on the fast path under both profiles,
/// bit for bit as the general path.
#[test]
fn fast_path_matches_general_on_the_small_iec_systems() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../rules");
    for name in ["tipper_basic", "tipper_classic", "tipper_3in", "table_3x3"] {
        let path = root.join(format!("{name}.fcl"));
        let text = std::fs::read_to_string(&path).unwrap();
        let checked = compile_fixture(name, &text);
        let block = &checked.module.blocks[0];
        for sem in [Semantics::Iec, Semantics::Fuzzylite] {
            let engine = Engine::new(block, &opts(sem)).unwrap();
            // Every term is flat beyond its RANGE's ends: `iec` need not clamp the inputs.
            let plan = engine.fast.as_ref().expect("on the fast path");
            assert!(!plan.clamps(), "{name} ({sem:?}) clamps");
            assert_fast_matches_general(block, engine, &format!("{name} ({sem:?})"));
        }
        // With a term that changes beyond the RANGE, `iec` clamps.
        let text = text.replace(
            "TERM poor := (0, 1) (4, 0);",
            "TERM poor := (-1, 1) (4, 0);",
        );
        let checked = compile_fixture(name, &text);
        let block = &checked.module.blocks[0];
        let engine = Engine::new(block, &opts(Semantics::Iec)).unwrap();
        if name.starts_with("tipper") {
            assert!(engine.fast.as_ref().unwrap().clamps(), "{name}");
        }
        assert_fast_matches_general(block, engine, &format!("{name} (iec, clamped)"));
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(96))]
    /// The fast path and the general path agree bit for bit on random weighted blocks, not only
    /// on the corpus and the fixture.
    #[test]
    fn fast_path_matches_general_on_random_blocks(
        draws in proptest::collection::vec(proptest::prelude::any::<u32>(), 64..256)
    ) {
        let text = random_weighted_block(&draws);
        let checked = compile_fixture("random.fcl", &text);
        let block = &checked.module.blocks[0];
        for sem in [Semantics::Fuzzylite, Semantics::Iec] {
            let engine = Engine::new(block, &opts(sem))
                .unwrap_or_else(|e| panic!("{text}\n{e:?}"));
            proptest::prop_assume!(engine.fast.is_some());
            assert_fast_matches_general(block, engine, &format!("{text} ({sem:?})"));
        }
    }

    /// The same on random IEC blocks: point terms of one to five points (steps now and then),
    /// singleton outputs, `WITH` weights, `DEFAULT` values and
    /// `NC`, under the `iec` profile and the `fuzzylite` one.
    #[test]
    fn fast_path_matches_general_on_random_iec_blocks(
        draws in proptest::collection::vec(proptest::prelude::any::<u32>(), 64..256)
    ) {
        let text = random_iec_block(&draws);
        let checked = compile_fixture("random_iec.fcl", &text);
        let block = &checked.module.blocks[0];
        for sem in [Semantics::Iec, Semantics::Fuzzylite] {
            let engine = Engine::new(block, &opts(sem))
                .unwrap_or_else(|e| panic!("{text}\n{e:?}"));
            proptest::prop_assert!(engine.fast.is_some(), "{text}: not on the fast path");
            assert_fast_matches_general(block, engine, &format!("{text} ({sem:?})"));
        }
    }
}

#[test]
fn prog_matches_eval_expr() {
    use super::kern::{Prog, ProgRegs};
    use crate::ir::{BinOp, Expr, Func};
    let var = |i: u32| Expr::Var {
        var: Handle::new(i),
    };
    let num = |value: f64| Expr::Num { value };
    let bin = |op, l: Expr, r: Expr| Expr::Binary {
        op,
        lhs: Box::new(l),
        rhs: Box::new(r),
    };
    let call = |func, args: Vec<Expr>| Expr::Call { func, args };
    let funcs = [
        Func::Sin,
        Func::Cos,
        Func::Tan,
        Func::Asin,
        Func::Acos,
        Func::Atan,
        Func::Atan2,
        Func::Sinh,
        Func::Cosh,
        Func::Tanh,
        Func::Exp,
        Func::Log,
        Func::Log10,
        Func::Sqrt,
        Func::Abs,
        Func::Floor,
        Func::Ceil,
        Func::Round,
        Func::Pow,
        Func::Fmod,
        Func::Min,
        Func::Max,
        Func::Eq,
        Func::Neq,
        Func::Lt,
        Func::Le,
        Func::Gt,
        Func::Ge,
    ];
    let ops = [
        BinOp::Add,
        BinOp::Sub,
        BinOp::Mul,
        BinOp::Div,
        BinOp::Rem,
        BinOp::Pow,
    ];
    // Variable 2 is the term's own (its point x); 0 and 1 are other variables.
    let mut exprs = vec![
        var(2),
        num(0.25),
        bin(BinOp::Div, call(Func::Sin, vec![var(2)]), var(2)),
        call(Func::Abs, vec![bin(BinOp::Sub, var(0), var(1))]),
        Expr::Neg {
            arg: Box::new(bin(BinOp::Sub, var(2), num(0.5))),
        },
        // A missing argument is NaN; an extra one is ignored.
        call(Func::Pow, vec![var(2)]),
        call(Func::Sin, vec![var(2), var(0)]),
        call(Func::Max, vec![]),
    ];
    for &f in &funcs {
        exprs.push(call(f, vec![var(2), bin(BinOp::Mul, var(0), num(1.5))]));
        exprs.push(call(f, vec![var(1), var(2)]));
    }
    for &op in &ops {
        exprs.push(bin(op, var(2), var(0)));
        exprs.push(bin(
            op,
            bin(op, num(-0.75), var(2)),
            bin(op, var(1), var(2)),
        ));
    }
    let mut xs: Vec<f64> = (0..=40).map(|i| -2.0 + f64::from(i) / 10.0).collect();
    xs.extend([f64::INFINITY, f64::NEG_INFINITY, f64::NAN, 0.0, -0.0, 1e300]);
    for e in &exprs {
        let (mut next, mut consts) = (3, Vec::new());
        let mut regs = ProgRegs {
            vars: 3,
            next: &mut next,
            size: 256,
            consts: &mut consts,
        };
        let prog = Prog::compile(e, 2, &mut regs).expect("compiles");
        let mut reg = Box::new([0.0; 256]);
        for &(r, v) in &consts {
            reg[usize::from(r)] = v;
        }
        for &a in &xs {
            for &x in &xs {
                let values = [a, 0.5 - a, 7.0];
                reg[..3].copy_from_slice(&values);
                let (p, q) = (prog.eval(&mut reg, x), eval_expr(e, &values, Some((2, x))));
                assert!(
                    p.to_bits() == q.to_bits() || (p.is_nan() && q.is_nan()),
                    "{e:?} at a = {a}, x = {x}: {p} vs {q}"
                );
            }
        }
    }
    // A variable without a register, or too few registers, keeps `eval_expr`.
    let (mut next, mut consts) = (3, Vec::new());
    let mut regs = ProgRegs {
        vars: 3,
        next: &mut next,
        size: 256,
        consts: &mut consts,
    };
    assert!(Prog::compile(&var(5), 2, &mut regs).is_none());
    let (mut next, mut consts) = (250, Vec::new());
    let mut regs = ProgRegs {
        vars: 3,
        next: &mut next,
        size: 256,
        consts: &mut consts,
    };
    assert!(Prog::compile(&exprs[4], 2, &mut regs).is_some());
    assert!(Prog::compile(&exprs[exprs.len() - 1], 2, &mut regs).is_none());
}

#[test]
fn mirrored_s_curve_is_the_z_curve() {
    use super::kern::Curve;
    let next = |x: f64| f64::from_bits(x.to_bits() + 1);
    let ends = [
        (0.2, 0.6),
        (-3.0, 1.5),
        (1.4, 1.5),
        (0.0, 1e-300),
        (1.0, next(1.0)),
        (1.0, next(next(1.0))),
        (0.6, 0.2),
        (0.5, 0.5),
        (f64::NAN, 1.0),
        (f64::NEG_INFINITY, 0.0),
    ];
    let mut mirrored = 0;
    for (s, e) in ends {
        let c = Curve::new(s, e);
        let Some(m) = c.mirrored() else {
            // Only degenerate ends (or NaN) keep the Z-shape's own kernel.
            let mid = 0.5 * (s + e);
            assert!(
                s >= mid || s.is_nan() || mid.is_nan(),
                "{s}..{e} not mirrored"
            );
            continue;
        };
        mirrored += 1;
        let mut xs: Vec<f64> = (0..=400)
            .map(|i| s + (e - s) * (f64::from(i) / 200.0 - 0.5))
            .collect();
        xs.extend([s, e, 0.5 * (s + e), next(s), next(e), 0.0, -0.0]);
        xs.extend([f64::INFINITY, f64::NEG_INFINITY, f64::NAN]);
        for x in xs {
            let z = Shape::ZShape { start: s, end: e };
            let (a, b) = (m.s(-x), membership(&z, x, &[], 0, Semantics::Fuzzylite));
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "{s}..{e} at {x}: {a} vs {b}"
            );
        }
    }
    assert_eq!(mirrored, 5);
}

#[test]
fn fast_path_adds_zero_weights_of_linear_terms_that_may_overflow() {
    // `a` overflows to inf above x = 1.8: where its weight is 0 the general path adds
    // 0 · inf = NaN, so the fast path must not skip it (the other output's terms it may).
    let text = r#"
FUNCTION_BLOCK big
VAR_INPUT
  x: REAL;
END_VAR
VAR_OUTPUT
  y: REAL;
  z: REAL;
END_VAR
FUZZIFY x
  RANGE := (0.000 .. 10.000);
  TERM lo := Triangle 0.000 1.000 2.000;
  TERM hi := Triangle 1.000 5.000 10.000;
END_FUZZIFY
DEFUZZIFY y
  RANGE := (-1.000 .. 1.000);
  TERM a := Linear 1e308 0.000;
  TERM b := 1.000;
  METHOD : COGS;
  DEFAULT := nan;
END_DEFUZZIFY
DEFUZZIFY z
  RANGE := (-1.000 .. 1.000);
  TERM c := Linear 2.000 1.000;
  TERM d := 1.000;
  METHOD : COGS;
  DEFAULT := nan;
END_DEFUZZIFY
RULEBLOCK rules
  RULE 1 : if x is lo then y is a and z is c
  RULE 2 : if x is hi then y is b and z is d
END_RULEBLOCK
END_FUNCTION_BLOCK
"#;
    let checked = compile_fixture("big.fcl", text);
    let block = &checked.module.blocks[0];
    let mut fast = Engine::new(block, &opts(Semantics::Fuzzylite)).unwrap();
    let mut out = [0.0; 2];
    fast.evaluate(&[5.0], &mut out);
    assert!(out[0].is_nan() && out[1] == 1.0, "{out:?}");
    assert_fast_matches_general(block, fast, "big.fcl");
}

#[test]
fn fast_path_matches_general_on_function_outputs() {
    // Function terms read their own variable (the weight), inputs, earlier outputs and
    // literals; `p` reads a later output (its previous value).
    let text = r#"
FUNCTION_BLOCK fun
VAR_INPUT
  x: REAL;
END_VAR
VAR_OUTPUT
  y: REAL;
  z: REAL;
  v: REAL;
END_VAR
FUZZIFY x
  RANGE := (0.000 .. 10.000);
  TERM lo := Triangle 0.000 2.000 6.000;
  TERM hi := Triangle 3.000 8.000 10.000;
END_FUZZIFY
DEFUZZIFY y
  RANGE := (-10.000 .. 10.000);
  TERM f := Function 3 * y - x / (y + 0.25);
  TERM g := 0.500;
  METHOD : COGS;
  DEFAULT := nan;
END_DEFUZZIFY
DEFUZZIFY z
  RANGE := (-10.000 .. 10.000);
  TERM p := Function fabs(y - v) ^ 1.5 + z;
  TERM q := Function atan2(z, x) * 2;
  METHOD : COGS;
  DEFAULT := nan | NC;
END_DEFUZZIFY
DEFUZZIFY v
  RANGE := (-10.000 .. 10.000);
  TERM r := Function -v + max(x, 4);
  METHOD : COGS;
  DEFAULT := 0.000;
END_DEFUZZIFY
RULEBLOCK rules
  RULE 1 : if x is lo then y is f and z is p and v is r
  RULE 2 : if x is hi then y is g and z is q
END_RULEBLOCK
END_FUNCTION_BLOCK
"#;
    let checked = compile_fixture("fun.fcl", text);
    let block = &checked.module.blocks[0];
    let fast = Engine::new(block, &opts(Semantics::Fuzzylite)).unwrap();
    assert!(fast.fast.is_some());
    assert_fast_matches_general(block, fast, "fun.fcl");
}

/// A block of two inputs with three terms on `x` (`x1`–`x3`) and two on `z` (`z1`, `z2`),
/// given as the text after `TERM name :=`, and four rules that read each term once, two of
/// them `x AND z` / `x OR z` (so that a packed group reads both variables).
fn five_term_block(x: [&str; 3], z: [&str; 2]) -> String {
    format!(
        r#"
FUNCTION_BLOCK five
VAR_INPUT
  x: REAL;
  z: REAL;
END_VAR
VAR_OUTPUT
  y: REAL;
END_VAR
FUZZIFY x
  RANGE := (0.000 .. 10.000);
  TERM x1 := {};
  TERM x2 := {};
  TERM x3 := {};
END_FUZZIFY
FUZZIFY z
  RANGE := (-2.000 .. 2.000);
  TERM z1 := {};
  TERM z2 := {};
END_FUZZIFY
DEFUZZIFY y
  RANGE := (0.000 .. 10.000);
  TERM a := 2.000;
  TERM b := 8.000;
  TERM c := 5.000;
  METHOD : COGS;
END_DEFUZZIFY
RULEBLOCK rules
  AND : PROD;
  OR : MAX;
  RULE 1 : if x is x1 and z is z1 then y is a
  RULE 2 : if x is x2 or z is z2 then y is b
  RULE 3 : if x is x3 then y is c
  RULE 4 : if z is z1 then y is b
END_RULEBLOCK
END_FUNCTION_BLOCK
"#,
        x[0], x[1], x[2], z[0], z[1]
    )
}

#[test]
fn gaussians_on_the_ported_exp_match_libm() {
    // Five Gaussian terms (two pairs, one reading both variables, and one padded), two of
    // them centred on grid points of `assert_fast_matches_general` (x = −1, z = 0: exp(−0));
    // then the same with two terms so narrow that most rows are beyond the port's range
    // (|x − m|²/2σ² ≥ 512: the list is redone on libm).
    for (narrow, needle) in [(1.5, 0.8), (0.05, 0.001)] {
        let text = five_term_block(
            [
                "Gaussian -1.000 0.700",
                &format!("Gaussian 5.000 {narrow}"),
                "Gaussian 3.000 4.000",
            ],
            ["Gaussian 0.000 0.300", &format!("Gaussian 1.000 {needle}")],
        );
        let checked = compile_fixture("gaussians.fcl", &text);
        let block = &checked.module.blocks[0];
        let fast = Engine::new(block, &opts(Semantics::Fuzzylite)).unwrap();
        let plan = fast.fast.as_ref().unwrap();
        assert_eq!(plan.ported_exp(), libm::exp_matches_host());
        assert_fast_matches_general(block, fast, &format!("σ = {narrow}, {needle}"));
    }
}

#[test]
fn bells_on_the_ported_pow_match_libm() {
    // Five Bell terms (a quad reading both variables, and one padded with copies): one
    // centred on a grid point of `assert_fast_matches_general` (x = −1: pow(+0, p)), slopes
    // 1.5 to 3, and one steep enough that far rows leave the port's range (pow ≥ 2⁷³⁸); then
    // slopes so steep that most rows do. A block with an exponent outside the port's range
    // (2b < 2⁻⁶⁵) stays on libm.
    for (steep, ported) in [(40.0, true), (400.0, true), (1e-21, false)] {
        let text = five_term_block(
            [
                "Bell -1.000 2.000 1.500",
                &format!("Bell 5.000 0.500 {steep}"),
                "Bell 3.000 4.000 3.000",
            ],
            ["Bell 0.300 0.700 2.000", "Bell 1.000 1.300 1.750 0.500"],
        );
        let checked = compile_fixture("bells.fcl", &text);
        let block = &checked.module.blocks[0];
        let fast = Engine::new(block, &opts(Semantics::Fuzzylite)).unwrap();
        let plan = fast.fast.as_ref().unwrap();
        assert_eq!(plan.ported_pow(), ported && libm::pow_matches_host());
        assert_fast_matches_general(block, fast, &format!("slope {steep}"));
    }
}

#[test]
fn partitions_evaluate_only_the_terms_around_x_and_match_the_general_path() {
    // `x`: a chain of eight S-, Z- and Pi-shapes (one with a negative height, whose μ outside
    // its support is −0; neighbours meeting at their feet), a partition; `z`: six Pi-shapes
    // whose supports nest (no chain), which stay on their list.
    // `x` is the first input, so the grid of `assert_fast_matches_general` jumps back from its
    // top to its bottom every few rows, and the registers of the run evaluated last must be
    // reset.
    let text = r#"
FUNCTION_BLOCK partition
VAR_INPUT
  x: REAL;
  z: REAL;
END_VAR
VAR_OUTPUT
  y: REAL;
END_VAR
FUZZIFY x
  RANGE := (0.000 .. 10.000);
  TERM low := ZShape 0.000 1.500;
  TERM p1 := PiShape 0.500 1.500 1.500 3.000;
  TERM p2 := PiShape 1.500 3.000 3.000 4.500 -0.500;
  TERM p3 := PiShape 3.000 4.500 4.500 6.000;
  TERM p4 := PiShape 4.500 6.000 6.500 7.000;
  TERM p5 := PiShape 6.000 7.000 7.000 8.000;
  TERM p6 := PiShape 7.000 8.000 8.000 9.500;
  TERM high := SShape 8.000 9.500;
END_FUZZIFY
FUZZIFY z
  RANGE := (-2.000 .. 2.000);
  TERM n1 := PiShape -2.000 -1.000 1.000 2.000;
  TERM n2 := PiShape -1.500 -0.500 0.500 1.500;
  TERM n3 := PiShape -1.000 -0.200 0.200 1.000;
  TERM n4 := PiShape -0.500 0.000 0.000 0.500;
  TERM n5 := PiShape -0.200 0.000 0.000 0.200;
  TERM n6 := PiShape -0.100 0.000 0.000 0.100;
END_FUZZIFY
DEFUZZIFY y
  RANGE := (0.000 .. 10.000);
  TERM a := 1.000;
  TERM b := 3.000;
  TERM c := 5.000;
  TERM d := 7.000;
  TERM e := 9.000;
  METHOD : COGS;
  DEFAULT := 0.000;
END_DEFUZZIFY
RULEBLOCK rules
  AND : MIN;
  RULE 1 : if x is low then y is a
  RULE 2 : if x is p1 then y is b
  RULE 3 : if x is p2 and z is n1 then y is c
  RULE 4 : if x is p3 then y is d
  RULE 5 : if x is p4 and z is n2 then y is e
  RULE 6 : if x is p5 then y is a
  RULE 7 : if x is p6 and z is n3 then y is b
  RULE 8 : if x is high then y is c
  RULE 9 : if z is n4 then y is d
  RULE 10 : if z is n5 then y is e
  RULE 11 : if z is n6 then y is a
END_RULEBLOCK
END_FUNCTION_BLOCK
"#;
    let checked = compile_fixture("partition.fcl", text);
    let block = &checked.module.blocks[0];
    let fast = Engine::new(block, &opts(Semantics::Fuzzylite)).unwrap();
    assert_eq!(fast.fast.as_ref().unwrap().partition_sizes(), vec![8]);
    assert_fast_matches_general(block, fast, "partition.fcl");
}

#[test]
fn fast_path_keeps_nan_through_a_flat_bell() {
    // A Bell of slope 0 is 1/2 everywhere but NaN at NaN (`pow(NaN, 0)` is 1): it keeps the
    // kernel's NaN test, the other Bell's list needs none.
    let text = r#"
FUNCTION_BLOCK bells
VAR_INPUT
  x: REAL;
END_VAR
VAR_OUTPUT
  y: REAL;
END_VAR
FUZZIFY x
  RANGE := (0.000 .. 10.000);
  TERM flat := Bell 5.000 2.000 0.000;
  TERM round := Bell 5.000 2.000 1.500 0.750;
END_FUZZIFY
DEFUZZIFY y
  RANGE := (0.000 .. 10.000);
  TERM a := 2.000;
  TERM b := 8.000;
  METHOD : COGS;
END_DEFUZZIFY
RULEBLOCK rules
  RULE 1 : if x is flat then y is a
  RULE 2 : if x is round then y is b
END_RULEBLOCK
END_FUNCTION_BLOCK
"#;
    let checked = compile_fixture("bells.fcl", text);
    let block = &checked.module.blocks[0];
    let fast = Engine::new(block, &opts(Semantics::Fuzzylite)).unwrap();
    assert_fast_matches_general(block, fast, "bells.fcl");
}

#[test]
fn wrong_slice_lengths_are_rejected_with_the_block_s_counts() {
    // `evaluate`'s contract: a caller bug panics with both counts, on either path, and the
    // engine still evaluates afterwards.
    let text = r#"
FUNCTION_BLOCK lin
VAR_INPUT
  x: REAL;
END_VAR
VAR_OUTPUT
  y: REAL;
END_VAR
FUZZIFY x
  RANGE := (0.000 .. 10.000);
  TERM lo := Triangle 0.000 0.000 10.000;
END_FUZZIFY
DEFUZZIFY y
  RANGE := (0.000 .. 10.000);
  TERM a := Linear 2.000 1.000;
  METHOD : COGS;
END_DEFUZZIFY
RULEBLOCK rules
  RULE 1 : if x is lo then y is a
END_RULEBLOCK
END_FUNCTION_BLOCK
"#;
    let checked = compile_fixture("lin.fcl", text);
    let fast = Engine::new(&checked.module.blocks[0], &opts(Semantics::Fuzzylite)).unwrap();
    assert!(fast.fast.is_some());
    let general = Engine::new(
        &mamdani(DefuzzMethod::Cog, DefaultValue::Value(5.0)),
        &opts(Semantics::Iec),
    )
    .unwrap();
    assert!(general.fast.is_none());
    for mut e in [fast, general] {
        for (n_in, n_out) in [(0, 1), (2, 1), (1, 0), (1, 2)] {
            let (inputs, mut outputs) = (vec![1.0; n_in], vec![0.0; n_out]);
            let err = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                e.evaluate(&inputs, &mut outputs)
            }))
            .expect_err("wrong lengths must be rejected");
            let msg = err.downcast_ref::<String>().expect("a formatted message");
            assert_eq!(
                msg,
                &format!(
                    "evaluate: {n_in} inputs and {n_out} outputs given, the block has 1 input \
                     and 1 output variables (one value per input variable, one slot per output \
                     variable)"
                )
            );
        }
        let y = eval1(&mut e, 1.0);
        assert!(y.is_finite(), "{y}");
    }
}

/// pyfuzzylite sets a NaN activation degree to 0: with one input missing (NaN), the rules on
/// the other still decide, on the fast path (which hands such a row to the general path) as on
/// the general one; a hedge that makes a degree NaN (`seldom` of 2) activates nothing either.
#[test]
fn nan_activations_are_zero_in_the_fuzzylite_profile() {
    let text = "FUNCTION_BLOCK ts
VAR_INPUT
  a: REAL;
  b: REAL;
END_VAR
VAR_OUTPUT
  y: REAL;
END_VAR
FUZZIFY a
  RANGE := (0.000 .. 1.000);
  TERM lo := Ramp 1.000 0.000;
END_FUZZIFY
FUZZIFY b
  RANGE := (0.000 .. 1.000);
  TERM hi := Ramp 0.000 1.000;
  TERM two := Triangle 0.000 0.500 1.000 2.000;
END_FUZZIFY
DEFUZZIFY y
  RANGE := (0.000 .. 100.000);
  TERM c1 := Constant 10.000;
  TERM c2 := Constant 20.000;
  TERM c3 := Constant 90.000;
  METHOD : COGS;
  DEFAULT := nan;
END_DEFUZZIFY
RULEBLOCK rb
  AND : MIN;
  RULE 1 : if a is lo then y is c1
  RULE 2 : if b is hi then y is c2
  RULE 3 : if b is seldom two then y is c3
END_RULEBLOCK
END_FUNCTION_BLOCK
";
    let checked = compile_fixture("nan.fcl", text);
    let block = &checked.module.blocks[0];
    let mut fast = Engine::new(block, &opts(Semantics::Fuzzylite)).unwrap();
    assert!(fast.fast.is_some());
    let mut general = Engine::new(block, &opts(Semantics::Fuzzylite)).unwrap();
    general.fast = None;
    for e in [&mut fast, &mut general] {
        let mut out = [0.0];
        // a missing: rule 2 alone (b = 1: μ(two) = 0, seldom(0) = 0).
        e.evaluate(&[f64::NAN, 1.0], &mut out);
        assert_eq!(out[0], 20.0);
        // b missing: rule 1 alone.
        e.evaluate(&[0.0, f64::NAN], &mut out);
        assert_eq!(out[0], 10.0);
        // both missing: nothing fires.
        e.evaluate(&[f64::NAN, f64::NAN], &mut out);
        assert!(out[0].is_nan());
        // b = 0.5: μ(two) = 2, seldom(2) = 1 − √(−0.5) = NaN → 0; rules 1 (a = 1: 0) and 2.
        e.evaluate(&[1.0, 0.5], &mut out);
        assert_eq!(out[0], 20.0);
    }
}
