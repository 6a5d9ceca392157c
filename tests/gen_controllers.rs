//! The generated controllers of every `rules/*.fcl` (and the code generator's own fixtures, a
//! MATLAB `.fis` among them, read under the `matlab` profile), compiled by `fuzzy!` into this test: bit-exact with the host emulation
//! (`fuzzyc::back::FixedEngine`) on ≥ 10 000 random inputs each, and, over the whole range of
//! the fixed type, outputs that stay inside the output RANGE (no wrap-around).

use fuzzy_runtime::fixed::types::I16F16;
use fuzzyc::back::{FixedEngine, GenOptions};
use fuzzyc::diag::SourceFile;
use fuzzyc::front::{self, FrontOptions};
use proptest::prelude::*;

mod bench_9x9 {
    fuzzy::fuzzy!(file = "rules/bench_9x9.fcl");
}
mod bench_9x9_cogs {
    fuzzy::fuzzy!(file = "rules/bench_9x9_cogs.fcl");
}
mod drive {
    fuzzy::fuzzy!(file = "rules/drive.fcl");
}
mod drive_3x3 {
    fuzzy::fuzzy!(file = "rules/drive_3x3.fcl");
}
mod drive_5x5 {
    fuzzy::fuzzy!(file = "rules/drive_5x5.fcl");
}
mod drive_7x7 {
    fuzzy::fuzzy!(file = "rules/drive_7x7.fcl");
}
mod drive_coa {
    fuzzy::fuzzy!(file = "rules/drive_coa.fcl");
}
mod drive_exp {
    fuzzy::fuzzy!(file = "rules/drive_exp.fcl");
}
mod drive_gauss {
    fuzzy::fuzzy!(file = "rules/drive_gauss.fcl");
}
mod drive_mm {
    fuzzy::fuzzy!(file = "rules/drive_mm.fcl");
}
mod table_3x3 {
    fuzzy::fuzzy!(file = "rules/table_3x3.fcl");
}
mod tipper_3in {
    fuzzy::fuzzy!(file = "rules/tipper_3in.fcl");
}
mod tipper_basic {
    fuzzy::fuzzy!(file = "rules/tipper_basic.fcl");
}
mod tipper_classic {
    fuzzy::fuzzy!(file = "rules/tipper_classic.fcl");
}
mod gen_9x9 {
    fuzzy::fuzzy!(file = "tests/fixtures/gen_9x9.fcl");
}
mod gen_9x9_cogs {
    fuzzy::fuzzy!(file = "tests/fixtures/gen_9x9_cogs.fcl");
}
mod gen_shapes {
    fuzzy::fuzzy!(file = "tests/fixtures/gen_shapes.fcl");
}
mod gen_defuzz {
    fuzzy::fuzzy!(file = "tests/fixtures/gen_defuzz.fcl");
}
mod gen_tipper {
    fuzzy::fuzzy!(file = "tests/fixtures/gen_tipper.fis");
}
mod gen_sugeno {
    fuzzy::fuzzy!(file = "tests/fixtures/gen_sugeno.fis");
}
/// Negated Mamdani conclusions (`.fis` output index `-k`): their complements are terms of the
/// tables' own.
mod gen_negated {
    fuzzy::fuzzy!(file = "tests/conformance/octave/fis/own/negated.fis");
}

/// Every `rules/*.fcl` must be listed here (and above), so a new file cannot go untested.
const COVERED: &[&str] = &[
    "bench_9x9.fcl",
    "bench_9x9_cogs.fcl",
    "drive.fcl",
    "drive_3x3.fcl",
    "drive_5x5.fcl",
    "drive_7x7.fcl",
    "drive_coa.fcl",
    "drive_exp.fcl",
    "drive_gauss.fcl",
    "drive_mm.fcl",
    "table_3x3.fcl",
    "tipper_3in.fcl",
    "tipper_basic.fcl",
    "tipper_classic.fcl",
];

#[test]
fn every_rules_file_is_covered() {
    let root = env!("CARGO_MANIFEST_DIR");
    let mut files: Vec<String> = std::fs::read_dir(format!("{root}/rules"))
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".fcl"))
        .collect();
    files.sort();
    assert_eq!(
        files, COVERED,
        "add the new rules file to tests/gen_controllers.rs"
    );
}

fn engine(path: &str) -> (FixedEngine, Vec<(i64, i64)>) {
    let root = env!("CARGO_MANIFEST_DIR");
    let text = std::fs::read_to_string(format!("{root}/{path}")).unwrap();
    let checked = front::compile(&SourceFile::new(path, text), &FrontOptions::default()).unwrap();
    let block = &checked.module.blocks[0];
    // The file's own profile, as `fuzzy!` compiles it (`matlab` for a `.fis`).
    let options = GenOptions {
        semantics: Some(checked.module.dialect.into()),
        ..GenOptions::default()
    };
    let engine = FixedEngine::new(block, &options).unwrap();
    let fx = engine.tables().fixed;
    let ranges = block
        .outputs()
        .map(|(_, v)| {
            let r = v.range.unwrap();
            (fx.to_raw(r.min), fx.to_raw(r.max))
        })
        .collect();
    (engine, ranges)
}

/// A small deterministic generator (no dependency): splitmix64.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Mostly inside ±2.5 (the ranges and a margin), sometimes anywhere in I16F16.
    fn input(&mut self) -> I16F16 {
        let r = self.next();
        if r.is_multiple_of(8) {
            I16F16::from_bits(self.next() as i32)
        } else {
            I16F16::from_bits((self.next() % 327_680) as i32 - 163_840)
        }
    }
}

macro_rules! controller_tests {
    ($module:ident, $path:literal, $ty:ident, $inputs:ident, [$($i:ident),+], [$($o:ident),+]) => {
        mod $module {
            use super::*;
            use crate::$module::{$ty, $inputs};

            #[test]
            fn bit_exact_with_the_host_emulation() {
                let (mut host, _) = engine($path);
                let mut generated = $ty::new();
                let mut rng = Rng(0x5EED ^ $path.len() as u64);
                let mut raw_out = [0i64; [$(stringify!($o)),+].len()];
                for n in 0..10_000 {
                    let inputs = $inputs { $($i: rng.input()),+ };
                    let raw_in = [$(inputs.$i.to_bits() as i64),+];
                    let out = generated.step(&inputs);
                    host.evaluate_raw(&raw_in, &mut raw_out);
                    let got = [$(out.$o.to_bits() as i64),+];
                    assert_eq!(got, raw_out, "step {n}, inputs {inputs:?}");
                }
            }

            proptest! {
                #[test]
                fn outputs_stay_in_range($($i in any::<i32>()),+) {
                    let (_, ranges) = engine($path);
                    let mut c = $ty::new();
                    let inputs = $inputs { $($i: I16F16::from_bits($i)),+ };
                    // Twice: the second step starts from the first one's NC state.
                    for _ in 0..2 {
                        let out = c.step(&inputs);
                        for (k, v) in [$(out.$o.to_bits() as i64),+].into_iter().enumerate() {
                            let (lo, hi) = ranges[k];
                            prop_assert!(lo <= v && v <= hi, "output {k} = {v} outside {lo}..={hi}");
                        }
                    }
                }

                #[test]
                fn extremes_stay_in_range(
                    $($i in prop_oneof![Just(i32::MIN), Just(i32::MAX), Just(0), Just(-1), Just(1)]),+
                ) {
                    let (_, ranges) = engine($path);
                    let mut c = $ty::new();
                    let out = c.step(&$inputs { $($i: I16F16::from_bits($i)),+ });
                    for (k, v) in [$(out.$o.to_bits() as i64),+].into_iter().enumerate() {
                        let (lo, hi) = ranges[k];
                        prop_assert!(lo <= v && v <= hi, "output {k} = {v} outside {lo}..={hi}");
                    }
                }
            }
        }
    };
}

mod checks {
    use super::*;
    controller_tests!(
        bench_9x9,
        "rules/bench_9x9.fcl",
        Bench9x9,
        Bench9x9Inputs,
        [error, derror],
        [valve]
    );
    controller_tests!(
        bench_9x9_cogs,
        "rules/bench_9x9_cogs.fcl",
        Bench9x9Cogs,
        Bench9x9CogsInputs,
        [error, derror],
        [valve]
    );
    controller_tests!(
        drive,
        "rules/drive.fcl",
        Drive,
        DriveInputs,
        [error, derror],
        [valve]
    );
    controller_tests!(
        drive_3x3,
        "rules/drive_3x3.fcl",
        Drive3x3,
        Drive3x3Inputs,
        [error, derror],
        [valve]
    );
    controller_tests!(
        drive_5x5,
        "rules/drive_5x5.fcl",
        Drive5x5,
        Drive5x5Inputs,
        [error, derror],
        [valve]
    );
    controller_tests!(
        drive_7x7,
        "rules/drive_7x7.fcl",
        Drive7x7,
        Drive7x7Inputs,
        [error, derror],
        [valve]
    );
    controller_tests!(
        drive_coa,
        "rules/drive_coa.fcl",
        DriveCoa,
        DriveCoaInputs,
        [error, derror],
        [valve]
    );
    controller_tests!(
        drive_exp,
        "rules/drive_exp.fcl",
        DriveExp,
        DriveExpInputs,
        [error, derror],
        [valve]
    );
    controller_tests!(
        drive_gauss,
        "rules/drive_gauss.fcl",
        DriveGauss,
        DriveGaussInputs,
        [error, derror],
        [valve]
    );
    controller_tests!(
        drive_mm,
        "rules/drive_mm.fcl",
        DriveMm,
        DriveMmInputs,
        [error, derror],
        [valve]
    );
    controller_tests!(
        table_3x3,
        "rules/table_3x3.fcl",
        Table3x3,
        Table3x3Inputs,
        [error, derror],
        [valve]
    );
    controller_tests!(
        tipper_3in,
        "rules/tipper_3in.fcl",
        Tipper3in,
        Tipper3inInputs,
        [service, food, ambience],
        [tip]
    );
    controller_tests!(
        tipper_basic,
        "rules/tipper_basic.fcl",
        TipperBasic,
        TipperBasicInputs,
        [service, food],
        [tip]
    );
    controller_tests!(
        tipper_classic,
        "rules/tipper_classic.fcl",
        TipperClassic,
        TipperClassicInputs,
        [service, food],
        [tip]
    );
    controller_tests!(
        gen_9x9,
        "tests/fixtures/gen_9x9.fcl",
        Gen9x9,
        Gen9x9Inputs,
        [error, derror],
        [valve]
    );
    controller_tests!(
        gen_9x9_cogs,
        "tests/fixtures/gen_9x9_cogs.fcl",
        Gen9x9Cogs,
        Gen9x9CogsInputs,
        [error, derror],
        [valve]
    );
    controller_tests!(
        gen_shapes,
        "tests/fixtures/gen_shapes.fcl",
        GenShapes,
        GenShapesInputs,
        [x, y],
        [out, s]
    );
    controller_tests!(
        gen_defuzz,
        "tests/fixtures/gen_defuzz.fcl",
        GenDefuzz,
        GenDefuzzInputs,
        [a, b],
        [coa, lm, rm, mm]
    );
    controller_tests!(
        gen_tipper,
        "tests/fixtures/gen_tipper.fis",
        Tipper,
        TipperInputs,
        [service, food],
        [tip]
    );
    controller_tests!(
        gen_negated,
        "tests/conformance/octave/fis/own/negated.fis",
        Negated,
        NegatedInputs,
        [load, speed],
        [power, brake]
    );
}

/// A first-order Sugeno `.fis` (`linear` conclusions evaluated from the raw inputs): bit-exact
/// with the host emulation, on random inputs and at the extremes of the type. Its output is not
/// bounded by its RANGE (inputs are not clamped under the `matlab` profile and `z = Σ c·x + k`
/// follows them, as in MATLAB), so the in-range checks of the other controllers do not apply;
/// the runtime saturates it into the fixed type (`fuzzy-runtime`'s
/// `linear_terms_of_the_raw_inputs`).
mod linear_sugeno {
    use super::*;
    use crate::gen_sugeno::{SugenoLevel, SugenoLevelInputs};

    #[test]
    fn bit_exact_with_the_host_emulation() {
        let (mut host, _) = engine("tests/fixtures/gen_sugeno.fis");
        let mut generated = SugenoLevel::new();
        let mut rng = Rng(0x5EED_5E6E);
        let mut raw_out = [0i64; 1];
        for n in 0..10_000 {
            let inputs = SugenoLevelInputs {
                level: rng.input(),
                rate: rng.input(),
            };
            let raw_in = [inputs.level.to_bits() as i64, inputs.rate.to_bits() as i64];
            let out = generated.step(&inputs);
            host.evaluate_raw(&raw_in, &mut raw_out);
            assert_eq!(
                [out.valve.to_bits() as i64],
                raw_out,
                "step {n}, inputs {inputs:?}"
            );
        }
    }

    #[test]
    fn extreme_inputs_are_bit_exact_too() {
        let (mut host, _) = engine("tests/fixtures/gen_sugeno.fis");
        let mut raw_out = [0i64; 1];
        let values = [
            i32::MIN,
            -(100 << 16),
            -(3 << 16),
            0,
            3 << 16,
            100 << 16,
            i32::MAX,
        ];
        for &a in &values {
            for &b in &values {
                let mut generated = SugenoLevel::new();
                let inputs = SugenoLevelInputs {
                    level: I16F16::from_bits(a),
                    rate: I16F16::from_bits(b),
                };
                let out = generated.step(&inputs);
                host.evaluate_raw(&[i64::from(a), i64::from(b)], &mut raw_out);
                assert_eq!(i64::from(out.valve.to_bits()), raw_out[0], "{inputs:?}");
            }
        }
    }
}
