//! COA, LM, RM and MM under the `jfuzzylogic` profile, against values derived by hand from
//! jFuzzyLogic's own source (the corpus has no jFuzzyLogic-made data for them):
//! repository `pcingola/jFuzzyLogic`, files
//! `src/net/sourceforge/jFuzzyLogic/defuzzifier/DefuzzifierCenterOfArea.java`,
//! `…/DefuzzifierLeftMostMax.java`, `…/DefuzzifierRightMostMax.java`,
//! `…/DefuzzifierMeanMax.java` and `…/DefuzzifierContinuous.java`.
//!
//! What those say, and what the expected values below follow:
//! * `stepSize = (max − min) / values.length`; the membership samples are taken at the
//!   accumulated `x = min; x += stepSize` (as for COG), but these four defuzzifiers report a
//!   sample's position as `min + stepSize * i`.
//! * COA: `for (low = 0, hi = n − 1; low < hi;) { if (sumLow <= sumHigh) { low++; sumLow +=
//!   values[low]; } else { hi--; sumHigh += values[hi]; } }`, NaN when `sumLow <= 0`, else
//!   `min + stepSize * low` (`values[0]` is never added).
//! * LM: the first `i` with `values[i] > max` (strict, from `max = 0`); RM: the last with
//!   `values[i] >= max`; MM: `maxX += min + stepSize * i` over every `i` with
//!   `values[i] == max`, divided by the count. NaN when `max <= 0` (nothing fired); NaN
//!   samples are skipped by the comparisons.
//!
//! The fixture samples the output at n = 10 points (stepSize = 0.1) so the arithmetic can be
//! followed by hand: with `x = 0.6` the rule fires at 0.6 and `MIN` cuts the trapezoid
//! `(0.45, 0) (0.55, 1) (0.85, 1) (0.95, 0)` there. The samples are at the accumulated
//! 0, 0.1, 0.2, 0.30000000000000004, 0.4, 0.5, 0.6, 0.7, 0.7999999999999999,
//! 0.8999999999999999, so the values are 0 ×5, ≈0.5, 0.6, 0.6, 0.6, ≈0.5: the maximum 0.6 is
//! reached at i = 6, 7, 8.

use fuzzyc::diag::SourceFile;
use fuzzyc::front::{self, FrontOptions};
use fuzzyc::interp::{Engine, EngineOptions};
use fuzzyc::ir::Semantics;

const FCL: &str = r#"FUNCTION_BLOCK jdefuzz
VAR_INPUT
  x : REAL;
END_VAR
VAR_OUTPUT
  o : REAL;
END_VAR
FUZZIFY x
  TERM a := (0, 0) (1, 1);
END_FUZZIFY
DEFUZZIFY o
  TERM flat := (0.45, 0) (0.55, 1) (0.85, 1) (0.95, 0);
  METHOD : @METHOD@;
  DEFAULT := 0.123;
  RANGE := (0 .. 1);
END_DEFUZZIFY
RULEBLOCK r
  AND : MIN;
  ACT : MIN;
  ACCU : MAX;
  RULE 1 : IF x IS a THEN o IS flat;
END_RULEBLOCK
END_FUNCTION_BLOCK
"#;

fn engine(method: &str) -> Engine {
    let source = SourceFile {
        name: format!("jdefuzz_{method}.fcl"),
        text: FCL.replace("@METHOD@", method),
    };
    let checked = front::compile(&source, &FrontOptions::default()).unwrap();
    Engine::new(
        &checked.module.blocks[0],
        &EngineOptions {
            semantics: Semantics::Jfuzzylogic,
            resolution: Some(10),
        },
    )
    .unwrap()
}

fn eval(method: &str, x: f64) -> f64 {
    let mut e = engine(method);
    let mut out = [0.0];
    e.evaluate(&[x], &mut out);
    out[0]
}

#[test]
fn left_most_max_is_the_first_maximum_at_min_plus_step_times_i() {
    // i = 6: 0.0 + 0.1 * 6 (the accumulated sample position is 0.6).
    assert_eq!(eval("LM", 0.6), 0.6000000000000001);
}

#[test]
fn right_most_max_is_the_last_maximum_at_min_plus_step_times_i() {
    // i = 8: 0.0 + 0.1 * 8 = 0.8 (the accumulated sample position is 0.7999999999999999).
    assert_eq!(eval("RM", 0.6), 0.8);
}

#[test]
fn mean_max_sums_the_maxima_left_to_right() {
    // ((0 + 0.6000000000000001) + 0.7000000000000001) + 0.8, divided by 3.
    assert_eq!(eval("MM", 0.6), 0.7000000000000002);
}

#[test]
fn center_of_area_walks_both_ends_and_skips_the_first_sample() {
    // low: 1..5 (sumLow ≈ 0.5), hi → 8 (sumHigh 0.6), low → 6 (1.1), hi → 7 (1.2), low → 7:
    // 0.0 + 0.1 * 7.
    assert_eq!(eval("COA", 0.6), 0.7000000000000001);
}

#[test]
fn a_maximum_at_the_first_sample() {
    // x = 1: degree 1, the cut is the whole trapezoid; its plateau covers i = 6, 7, 8 again.
    assert_eq!(eval("LM", 1.0), 0.6000000000000001);
    assert_eq!(eval("RM", 1.0), 0.8);
    // A term whose only non-zero sample is i = 0: COA never adds values[0], so sumLow stays 0
    // and the result is NaN → DEFAULT; LM / RM / MM find it at min + 0.1 * 0 = 0.
    let text = FCL.replace(
        "(0.45, 0) (0.55, 1) (0.85, 1) (0.95, 0)",
        "(0, 1) (0.05, 0)",
    );
    for (method, expected) in [("COA", 0.123), ("LM", 0.0), ("RM", 0.0), ("MM", 0.0)] {
        let source = SourceFile {
            name: "edge.fcl".into(),
            text: text.replace("@METHOD@", method),
        };
        let checked = front::compile(&source, &FrontOptions::default()).unwrap();
        let mut e = Engine::new(
            &checked.module.blocks[0],
            &EngineOptions {
                semantics: Semantics::Jfuzzylogic,
                resolution: Some(10),
            },
        )
        .unwrap();
        let mut out = [f64::NAN];
        e.evaluate(&[1.0], &mut out);
        assert_eq!(out[0], expected, "{method}");
    }
}

#[test]
fn nothing_fired_gives_the_default() {
    // x = 0: degree 0, every sample 0: `max <= 0` / `sumLow <= 0` → NaN → DEFAULT.
    for method in ["COA", "LM", "RM", "MM"] {
        assert_eq!(eval(method, 0.0), 0.123, "{method}");
    }
}
