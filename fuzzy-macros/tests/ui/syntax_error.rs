fuzzy::fuzzy! {
    FUNCTION_BLOCK tiny
    VAR_INPUT x : REAL; RANGE := (-1 .. 1); END_VAR
    VAR_OUTPUT y : REAL; RANGE := (0 .. 1); END_VAR
    FUZZIFY x TERM lo := (-1, 1) (1, 0); END_FUZZIFY
    DEFUZZIFY y TERM a := 0; METHOD : COGS; DEFAULT := 0; END_DEFUZZIFY
    RULEBLOCK r AND : MIN; ACCU : MAX;
        RULE 1 : IF x IZ lo THEN y IS a;
    END_RULEBLOCK
    END_FUNCTION_BLOCK
}

fn main() {}
