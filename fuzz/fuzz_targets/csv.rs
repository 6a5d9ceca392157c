//! CSV bytes → the input path of `fuzzyc eval`, as far as the library reaches it: the `csv`
//! reader with eval's settings (header, `Trim::All`), header → input mapping (case-insensitive,
//! each once, all present), cells parsed as f64, then `interp::Engine::evaluate` of
//! `rules/drive.fcl` per row. The row parser itself (`parse_rows`) lives in the binary
//! (`fuzzyc/src/cli/eval.rs`) and is private, so this is a faithful copy of its steps, not the
//! function itself. Asserts: no panic; finite inputs give finite outputs.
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
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(data);
    let Ok(header) = reader.headers().cloned() else {
        return;
    };
    let mut map = Vec::new();
    for h in header.iter() {
        let Some(k) = inputs.iter().position(|i| i.eq_ignore_ascii_case(h)) else {
            return;
        };
        if map.contains(&k) {
            return;
        }
        map.push(k);
    }
    if map.len() != inputs.len() {
        return;
    }
    let mut row = vec![0.0; inputs.len()];
    let mut out = vec![0.0; engine.output_names().len()];
    for record in reader.records() {
        let Ok(record) = record else {
            return;
        };
        for (c, field) in record.iter().enumerate() {
            let Ok(x) = field.parse::<f64>() else {
                return;
            };
            row[map[c]] = x;
        }
        engine.evaluate(&row, &mut out);
        if row.iter().all(|x| x.is_finite()) {
            assert!(
                out.iter().all(|y| y.is_finite()),
                "inputs {row:?} gave {out:?}"
            );
        }
    }
});
