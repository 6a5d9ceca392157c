// The path is relative to the CARGO_MANIFEST_DIR of trybuild's generated crate
// (target/tests/trybuild/fuzzy-macros), hence the climb back to the repository.
fuzzy::fuzzy!(file = "../../../../fuzzy-macros/tests/ui/file_error.fcl");

fn main() {}
