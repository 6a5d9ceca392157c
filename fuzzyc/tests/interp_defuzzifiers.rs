//! COA, LM, RM, MM and COG under the `fuzzylite` profile against pyfuzzylite 8.0.6 itself
//! (Bisector, SmallestOfMaximum, LargestOfMaximum, MeanOfMaximum, Centroid at resolution 1000),
//! with hedges and a probabilistic-sum ACCU. The corpus only exercises COG, COGS and MM, so these
//! reference values were computed with pyfuzzylite 8.0.6 from the equivalent FLL engine
//! (`engine.input_variable("Ambient").value = i / 40; engine.process()`).

use fuzzyc::diag::SourceFile;
use fuzzyc::front::{self, FrontOptions};
use fuzzyc::interp::{Engine, EngineOptions};
use fuzzyc::ir::Semantics;

const FCL: &str = r#"FUNCTION_BLOCK Defuzz

VAR_INPUT
  Ambient: REAL;
END_VAR

VAR_OUTPUT
  Power: REAL;
END_VAR

FUZZIFY Ambient
  RANGE := (0.000 .. 1.000);
  TERM DARK := Triangle 0.000 0.250 0.500;
  TERM MEDIUM := Triangle 0.250 0.500 0.750;
  TERM BRIGHT := Triangle 0.500 0.750 1.000;
END_FUZZIFY

DEFUZZIFY Power
  RANGE := (0.000 .. 1.000);
  TERM LOW := Triangle 0.000 0.250 0.500;
  TERM MEDIUM := Trapezoid 0.200 0.400 0.600 0.800;
  TERM HIGH := Gaussian 0.750 0.100;
  METHOD : @METHOD@;
  ACCU : ASUM;
  DEFAULT := nan;
END_DEFUZZIFY

RULEBLOCK mamdani
  ACT : MIN;
  RULE 1 : if Ambient is DARK then Power is very HIGH
  RULE 2 : if Ambient is MEDIUM then Power is somewhat MEDIUM
  RULE 3 : if Ambient is BRIGHT then Power is extremely LOW
  RULE 4 : if Ambient is seldom BRIGHT then Power is MEDIUM
END_RULEBLOCK

END_FUNCTION_BLOCK
"#;

/// pyfuzzylite's output at Ambient = i/40, i = 0..=40, one line per defuzzifier.
const PYFUZZYLITE: &str = r#"Bisector nan 0.7075 0.7305 0.7405 0.7445 0.7465 0.7475 0.7475 0.7485 0.7485 0.7485 0.6765 0.6365000000000001 0.6015 0.5715 0.5475 0.5295 0.5155 0.5065000000000001 0.5015000000000001 0.4995 0.4965 0.4875 0.47350000000000003 0.4555 0.4365 0.4235 0.4165 0.41350000000000003 0.41350000000000003 0.4175 0.3955 0.3845 0.3765 0.3755 0.3855 0.4055 0.4285 0.4555 0.4815 nan
SmallestOfMaximum nan 0.4475 0.4965 0.5315 0.5595 0.5835 0.6075 0.6315000000000001 0.6565 0.6855 0.7495 0.6855 0.6565 0.6315000000000001 0.6075 0.5835 0.5595 0.5315 0.4965 0.4475 0.4005 0.3905 0.3795 0.3675 0.3555 0.3415 0.3265 0.3095 0.2695 0.2545 0.4005 0.2545 0.2695 0.2945 0.3115 0.3005 0.2895 0.2775 0.2635 0.2455 nan
LargestOfMaximum nan 0.9995 0.9995 0.9685 0.9405 0.9165 0.8925000000000001 0.8685 0.8435 0.8145 0.7505000000000001 0.7365 0.7105 0.6895 0.6735 0.6585 0.6445 0.6325000000000001 0.6205 0.6095 0.5995 0.4945 0.47950000000000004 0.4545 0.4195 0.3745 0.3295 0.3095 0.2695 0.2545 0.5995 0.2545 0.2695 0.2945 0.3295 0.3745 0.4195 0.4545 0.47950000000000004 0.4945 nan
MeanOfMaximum nan 0.7234999999999999 0.7479999999999999 0.75 0.75 0.75 0.75 0.75 0.75 0.75 0.75 0.7110000000000001 0.6834999999999999 0.6605 0.6405000000000001 0.621 0.602 0.5820000000000001 0.5585 0.5285 0.5 0.44250000000000006 0.4295 0.411 0.3875 0.35800000000000004 0.328 0.3095 0.2695 0.2545 0.5 0.2545 0.2695 0.2945 0.3205 0.3375 0.35450000000000004 0.366 0.3715 0.37000000000000005 nan
Centroid nan 0.7075045183890164 0.7296953439451337 0.74023933829383 0.7440331760109667 0.7458447450358232 0.7468546068668077 0.7474710162685003 0.7478650876317882 0.748114400243337 0.7482362563580229 0.639573614802416 0.611536428662814 0.5904185858686439 0.5716977193816231 0.5542280019694784 0.5378922606861568 0.5231055160788376 0.5106691602361192 0.5026341600091498 0.5 0.4954519615429179 0.48334536020070556 0.4667945013008677 0.44942319138907266 0.4343661503022867 0.42517923612188097 0.42104551214871616 0.41931993339006884 0.418236826914827 0.4124446196291343 0.403240561836501 0.3979153615288761 0.39408320823716875 0.39316836228851937 0.3986 0.41250344004723616 0.4323641642881486 0.4569128063931862 0.48266798585002735 nan
"#;

#[test]
fn integral_defuzzifiers_match_pyfuzzylite() {
    for line in PYFUZZYLITE.lines().filter(|l| !l.is_empty()) {
        let mut cols = line.split_whitespace();
        let method = match cols.next().unwrap() {
            "Bisector" => "COA",
            "SmallestOfMaximum" => "LM",
            "LargestOfMaximum" => "RM",
            "MeanOfMaximum" => "MM",
            "Centroid" => "COG",
            other => panic!("unknown defuzzifier {other}"),
        };
        let expected: Vec<f64> = cols.map(|v| v.parse().unwrap()).collect();
        assert_eq!(expected.len(), 41);
        let source = SourceFile {
            name: format!("defuzz_{method}.fcl"),
            text: FCL.replace("@METHOD@", method),
        };
        let checked = front::compile(&source, &FrontOptions::default()).unwrap();
        let mut engine = Engine::new(
            &checked.module.blocks[0],
            &EngineOptions {
                semantics: Semantics::Fuzzylite,
                resolution: None,
            },
        )
        .unwrap();
        let mut out = [0.0];
        for (i, &want) in expected.iter().enumerate() {
            engine.evaluate(&[i as f64 / 40.0], &mut out);
            let got = out[0];
            assert!(
                (got.is_nan() && want.is_nan()) || (got - want).abs() <= 1e-12,
                "{method} at {}: {got} vs pyfuzzylite {want}",
                i as f64 / 40.0
            );
        }
    }
}
