//! Fixtures that together use every construct of each dialect (IR snapshots, fmt round trip).

/// Every construct of the iec dialect, RULETABLE and OPTION included.
pub const IEC: &str = r#"
(* iec: points, singletons, hedges, NOT, IS NOT, parentheses, WITH, several conclusions,
   RANGE in the declaration, OPTION, RULETABLE *)
FUNCTION_BLOCK iec_all
VAR_INPUT
    err : REAL RANGE := (-1 .. 1);
    rate : REAL;
END_VAR
VAR_OUTPUT
    valve : REAL;
    lamp : REAL;
END_VAR
FUZZIFY err
    TERM neg := (-1, 1) (0, 0);
    TERM zero := (-1, 0) (0, 1) (1, 0);
    TERM pos := (0, 0) (1, 1);
END_FUZZIFY
FUZZIFY rate
    RANGE := (-2 .. 2);
    TERM slow := TRAPE -2 -2 -1 1;
    TERM fast := TRIAN -1 2 2;
END_FUZZIFY
DEFUZZIFY valve
    RANGE := (0 .. 1);
    TERM shut := (0, 1) (0.5, 0);
    TERM half := TRIAN 0 0.5 1;
    TERM open := (0.5, 0) (1, 1);
    METHOD : COA;
    DEFAULT := NC;
END_DEFUZZIFY
DEFUZZIFY lamp
    TERM off := 0;
    TERM on := 1;
    METHOD : COGS;
    DEFAULT := 0;
END_DEFUZZIFY
RULEBLOCK main
    AND : PROD;
    ACT : MIN;
    ACCU : MAX;
    RULE 1 : IF err IS neg OR err IS zero AND rate IS slow THEN valve IS shut, lamp IS on;
    RULE 2 : IF NOT (err IS pos OR rate IS fast) THEN valve IS half WITH 0.5;
    RULE 3 : IF err IS NOT very neg AND rate IS somewhat fast THEN valve IS open;
    RULE 4 : IF err IS extremely pos OR err IS seldom zero OR rate IS any slow THEN lamp IS off;
    RULETABLE IF err AND rate THEN valve WITH 0.8
             slow  fast ;
        neg  : shut  half ;
        pos  : open  _ ;
    END_RULETABLE
END_RULEBLOCK
OPTION
    RESOLUTION := 200;
END_OPTION
END_FUNCTION_BLOCK
"#;

/// Every construct of the jFuzzyLogic dialect: its shape keywords, extra norms, several blocks.
pub const JFL: &str = r#"
/* jFuzzyLogic: every shape keyword, lower-case keywords, term points naming a variable,
   RANGE after a declaration, COGF, several blocks, equal AND/OR precedence */
function_block shapes
var_input
    x : real; RANGE := (0 .. 10);
    knee : real;
end_var
var_output
    y : real;
    z : real;
end_var
fuzzify x
    term a := trian 0 1 2;
    term b := trape 1 2 3 4;
    term c := gauss 5 1;
    term d := gauss2 4 1 6 2;
    term e := gbell 2 4 5;      // a b m
    term f := sigm 3 7;         // gain centre
    term g := dsigm 4 2 4 8;
    term h := cosine 2 5;       // half width, centre
    term i := (0, 0) (knee, 1) (10, 0);
    term j := 5;
end_fuzzify
defuzzify y
    range := (0 .. 10);
    term lo := singletons (1, 1) (2, 0.5);
    term hi := 8;
    method : cogs;
    default := 0;
end_defuzzify
defuzzify z
    term f1 := function (x * 0.5) + 2 * sin(knee) - 3 ^ 2;
    method : cogf;
    default := 0;
end_defuzzify
ruleblock r
    or : max;
    accu : sum;
    rule 1 : if x is a or x is b and x is c then y is lo;
    rule 2 : if x is d or x is e or x is f or x is g or x is h or x is i or x is j then y is hi, z is f1;
end_ruleblock
end_function_block

FUNCTION_BLOCK second
VAR_INPUT u : REAL; END_VAR
VAR_OUTPUT v : REAL; END_VAR
FUZZIFY u TERM t := TRIAN 0 1 2; END_FUZZIFY
DEFUZZIFY v TERM s := TRIAN 0 1 2; METHOD : MM; DEFAULT := 1; RANGE := (0 .. 2); END_DEFUZZIFY
RULEBLOCK r2 AND : MIN; ACCU : MAX; RULE 1 : IF u IS t THEN v IS s; END_RULEBLOCK
END_FUNCTION_BLOCK
"#;

/// Every construct of the fuzzylite dialect, with its quirks (an empty `METHOD`, an empty
/// `RANGE` on a Takagi-Sugeno output).
pub const FUZZYLITE: &str = r#"# fuzzylite: class-name shapes with heights, ACCU in DEFUZZIFY, lower-case rules
% a percent comment line
FUNCTION_BLOCK lite

VAR_INPUT
  in1: REAL;
  in2: REAL;
END_VAR

VAR_OUTPUT
  out: REAL;
  ts: REAL;
END_VAR

FUZZIFY in1
  ENABLED : TRUE;
  RANGE := (0.000 .. 1.000);
  TERM a := Triangle 0.000 0.250 0.500 0.800;
  TERM b := Trapezoid 0.250 0.500 0.750 1.000
  TERM c := Rectangle 0.1 0.2;
  TERM d := Discrete 0.0 0.0 0.5 1.0 1.0 0.0;
  TERM e := Bell 0.5 0.2 3.0;
  TERM f := Cosine 0.5 0.4;
  TERM g := Gaussian 0.5 0.1;
  TERM h := GaussianProduct 0.4 0.1 0.6 0.1;
  TERM i := PiShape 0.1 0.3 0.6 0.9;
  TERM j := SigmoidDifference 0.2 20.0 20.0 0.8;
  TERM k := SigmoidProduct 0.2 20.0 -20.0 0.8;
  TERM l := Spike 0.5 1.0;
  TERM m := Binary 0.5 inf;
  TERM n := Concave 0.5 0.8;
  TERM o := Ramp 0.0 1.0;
  TERM p := Sigmoid 0.5 -20.0;
  TERM q := SShape 0.2 0.8;
  TERM r := ZShape 0.2 0.8;
  TERM s := Arc 0.0 1.0;
  TERM t := SemiEllipse 0.2 0.8 0.5;
END_FUZZIFY

FUZZIFY in2
  RANGE := (-inf .. inf);
  TERM low := Ramp 1.0 0.0;
  TERM high := Ramp 0.0 1.0;
END_FUZZIFY

DEFUZZIFY out
  ENABLED : TRUE;
  RANGE := (0.000 .. 1.000);
  LOCK : PREVIOUS, RANGE;
  TERM small := Triangle 0.0 0.0 0.5;
  TERM big := Function lt(x, 0.5) * 0 + ge(x, 0.5) * (2 * x - 1);
  METHOD : MM;
  ACCU : MAX;
  DEFAULT := nan;
END_DEFUZZIFY

DEFUZZIFY ts
  RANGE := (0.000 .. 0.000);
  TERM k := 0.5;
  TERM c := Constant -1.5;
  TERM lin := Linear 1.0 -2.0 0.5;
  METHOD :
  DEFAULT := nan | NC;
END_DEFUZZIFY

RULEBLOCK
  AND : MIN;
  OR : MAX;
  ACT : MIN;
  RULE 1 : if in1 is a or in1 is b and in2 is low then out is very small and ts is k with 0.5
  RULE 2 : if in1 is not c or in1 is extremely d or in1 is somewhat e or in1 is seldom f then out is big
  RULE 3 : if in1 is g or in1 is h or in1 is i or in1 is j or in1 is k or in1 is l then ts is c
  RULE 4 : if in1 is m or in1 is n or in1 is o or in1 is p or in1 is q or in1 is r then ts is lin
  RULE 5 : if in1 is s or in1 is t or in2 is high then out is small
  RULE 6 : if in2 is any then ts is k
END_RULEBLOCK

END_FUNCTION_BLOCK
"#;
