//! Bytes named `fuzz.fll`, read by the `.fll` front end as `fuzzyc check x.fll` reads them; the checks are
//! `front_common::check`'s.
#![no_main]

#[path = "front_common.rs"]
mod front_common;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| front_common::check("fuzz.fll", data));
