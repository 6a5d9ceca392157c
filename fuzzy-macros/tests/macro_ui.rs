//! Compile-fail tests of `fuzzy!` (trybuild): errors are `compile_error!`s on the offending
//! token in token mode, with `path:line:col` and the source line in file mode.

#[test]
fn compile_fail() {
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
}
