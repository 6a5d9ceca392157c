//! `fuzzyc bench`: the evaluation cost of a function block on the user's own rows.
//!
//! The rows (`--input` CSV or `--grid N`) are made and the block compiled first, with `eval`'s
//! loader ([`super::eval::prepare`]) and its errors; the timed part only evaluates them, in
//! order, on one engine (so `NC` state carries over, as in `eval`), and sums every output
//! into a checksum (which keeps the work from being optimised away and tells two runs apart).
//!
//! Without `--passes`: a warm-up pass, then [`ROUNDS`] timed rounds of as many passes as make
//! a round last about [`ROUND_SECONDS`]; it prints the median evaluations per second and
//! nanoseconds per evaluation, with the fastest and slowest round. With `--passes K`: exactly
//! K passes, untimed, and only the checksum, so that instruction counters can subtract two
//! runs (`valgrind --tool=callgrind fuzzyc bench F --passes 1`, then `--passes 2`: the
//! difference is one pass, without start-up and parsing).

use super::eval::{Built, Failure, Source, finish, fmt_f64, prepare};
use fuzzyc::rows::Rows;
use std::hint::black_box;
use std::process::ExitCode;
use std::time::Instant;

/// Measure how fast a function block evaluates (evaluations per second, ns per evaluation).
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub source: Source,
    /// Run exactly K passes over the rows and print only the checksum (for instruction
    /// counters: the difference of `--passes 2` and `--passes 1` is one pass).
    #[arg(long, value_name = "K")]
    pub passes: Option<u64>,
}

/// Timed rounds (the median and the spread are over these).
pub const ROUNDS: usize = 7;

/// About how long one timed round lasts.
pub const ROUND_SECONDS: f64 = 0.1;

/// Runs the subcommand.
pub fn run(args: &Args) -> ExitCode {
    finish(run_inner(args))
}

fn run_inner(args: &Args) -> Result<String, Failure> {
    let (mut engine, _, rows) = prepare(&args.source, false)?;
    if rows.n == 0 {
        return Err(Failure::Message(
            "no rows to evaluate: the input has a header but no data".into(),
        ));
    }
    let no = match &engine {
        Built::F64(e) => e.output_names().len(),
        Built::Fixed(e) => e.outputs.len(),
    };
    let mut out = vec![0.0; no];
    if let Some(k) = args.passes {
        let mut sum = 0.0;
        for _ in 0..k {
            sum += pass(&mut engine, &rows, &mut out);
        }
        return Ok(format!("checksum {}\n", fmt_f64(sum)));
    }
    let mut sum = pass(&mut engine, &rows, &mut out);
    // Passes per round: from one timed pass, enough for about ROUND_SECONDS.
    let t = Instant::now();
    sum += pass(&mut engine, &rows, &mut out);
    let once = t.elapsed().as_secs_f64().max(1e-9);
    let per_round = ((ROUND_SECONDS / once).ceil() as u64).clamp(1, 1_000_000);
    let mut ns = Vec::with_capacity(ROUNDS);
    for _ in 0..ROUNDS {
        let t = Instant::now();
        for _ in 0..per_round {
            sum += pass(&mut engine, &rows, &mut out);
        }
        let s = t.elapsed().as_secs_f64();
        ns.push(s * 1e9 / (per_round as f64 * rows.n as f64));
    }
    ns.sort_by(f64::total_cmp);
    let (fast, median, slow) = (ns[0], ns[ROUNDS / 2], ns[ROUNDS - 1]);
    let eps = |ns: f64| if ns > 0.0 { 1e9 / ns } else { f64::INFINITY };
    let mut text = String::new();
    text += &format!(
        "{} rows x {per_round} passes per round, {ROUNDS} rounds\n",
        rows.n
    );
    text += &format!(
        "evaluations per second: {} (median; rounds {} .. {})\n",
        si(eps(median)),
        si(eps(slow)),
        si(eps(fast))
    );
    text += &format!("ns per evaluation: {median:.1} (median; rounds {fast:.1} .. {slow:.1})\n");
    text += &format!("checksum {}\n", fmt_f64(sum));
    Ok(text)
}

/// One pass over the rows, in order; the sum of every output.
fn pass(engine: &mut Built, rows: &Rows, out: &mut [f64]) -> f64 {
    let ni = rows.inputs.len() / rows.n.max(1);
    match engine {
        Built::F64(e) => each_row(rows, ni, out, |row, out| e.evaluate(row, out)),
        Built::Fixed(e) => each_row(rows, ni, out, |row, out| e.engine.evaluate(row, out)),
    }
}

/// `eval` over every row (`ni` inputs each), summing the outputs.
#[inline(always)]
fn each_row(
    rows: &Rows,
    ni: usize,
    out: &mut [f64],
    mut eval: impl FnMut(&[f64], &mut [f64]),
) -> f64 {
    let mut sum = 0.0;
    if ni == 0 {
        for _ in 0..rows.n {
            eval(black_box(&[]), out);
            sum += out.iter().sum::<f64>();
        }
        return sum;
    }
    for row in rows.inputs.chunks_exact(ni) {
        eval(black_box(row), out);
        sum += out.iter().sum::<f64>();
    }
    sum
}

/// `12.3 M`, `456.7 k`, `89.0`.
fn si(x: f64) -> String {
    if x >= 1e9 {
        format!("{:.2} G", x / 1e9)
    } else if x >= 1e6 {
        format!("{:.2} M", x / 1e6)
    } else if x >= 1e3 {
        format!("{:.2} k", x / 1e3)
    } else {
        format!("{x:.1}")
    }
}

#[cfg(test)]
mod tests {
    use super::si;

    #[test]
    fn rates_print_with_a_prefix() {
        assert_eq!(si(12_345_678.0), "12.35 M");
        assert_eq!(si(456_700.0), "456.70 k");
        assert_eq!(si(89.0), "89.0");
        assert_eq!(si(2.5e9), "2.50 G");
    }
}
