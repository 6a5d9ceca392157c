//! CSV bytes → `fuzzyc::rows::parse_rows` (the reader of `fuzzyc eval --input`) against the
//! inputs of `rules/drive.fcl`, then `interp::Engine::evaluate` on every row it accepts.
//! Asserts: no panic; an error names a line; the rows hold exactly n × inputs finite numbers;
//! finite inputs give finite outputs.
#![no_main]

use fuzzyc::diag;
use fuzzyc::front::{self, FrontOptions};
use fuzzyc::interp::{Engine, EngineOptions};
use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;

fn engine() -> Engine {
    static BLOCK: OnceLock<fuzzyc::ir::FunctionBlock> = OnceLock::new();
    let block = BLOCK.get_or_init(|| {
        let decoded = diag::decode("drive.fcl", fuzzyc::drive::DRIVE_FCL.as_bytes());
        let checked = front::compile(&decoded.source, &FrontOptions::default()).expect("drive.fcl");
        checked.module.blocks[0].clone()
    });
    Engine::new(block, &EngineOptions::default()).expect("engine")
}

fuzz_target!(|data: &[u8]| {
    let mut engine = engine();
    let inputs: Vec<String> = engine.input_names().to_vec();
    let rows = match fuzzyc::rows::parse_rows("case.csv", data, &inputs) {
        Ok((_, rows)) => rows,
        Err(message) => {
            assert!(
                message.contains("line "),
                "an error without a line: {message}"
            );
            return;
        }
    };
    let ni = inputs.len();
    assert_eq!(rows.inputs.len(), rows.n * ni);
    assert!(rows.inputs.iter().all(|x| x.is_finite()));
    let mut out = vec![0.0; engine.output_names().len()];
    for row in rows.inputs.chunks(ni) {
        engine.evaluate(row, &mut out);
        assert!(
            out.iter().all(|y| y.is_finite()),
            "inputs {row:?} gave {out:?}"
        );
    }
});
