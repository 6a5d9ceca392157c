fuzzy::fuzzy!(file = "rules/does_not_exist.fcl");

fn main() {}
