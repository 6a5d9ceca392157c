//! Ports of the glibc functions that the fast path calls for every Gaussian term (`exp`),
//! every Bell term (`pow`) and every Tsukamoto inversion of a Sigmoid term (`log`).
//!
//! Identical results need the host's own function, and a call into libm costs a small block
//! ~50 instructions per Gaussian term and ~130 per Bell term (the call, glibc's errno wrapper,
//! the registers spilled around it): a third of `sugeno1`'s evaluation, more than half of
//! `membrn1`'s. Inlined into code built with FMA, the ports cost ~30 and ~90. They are used
//! only where they reproduce this host's libm ([`exp_matches_host`], [`pow_matches_host`],
//! [`log_matches_host`]; `log` saves less, ~9 of ~50, glibc's being lean);
//! elsewhere the fast path calls libm as before, and the general path always does.

pub(crate) mod exp;
pub(crate) mod log;
pub(crate) mod pow;

pub(crate) use exp::exp;
pub(crate) use log::log;
pub(crate) use pow::pow;

use std::sync::OnceLock;

/// Inputs where glibc's FMA build of `exp` is neither correctly rounded nor equal to its build
/// without FMA: a host with any other `exp` (glibc without FMA, a correctly rounded libm,
/// another algorithm) gives a different result on some of them.
const EXP_PROBES: [(u64, u64); 24] = [
    (0x3fcce93bec84f83b, 0x3ff40df783f8589d),
    (0x401287285c196718, 0x4059adf7f7990593),
    (0x4030fd939175598c, 0x4176d1a3bee7207f),
    (0xbfca0eb491337730, 0x3fea1b1d9cbe2f85),
    (0xbfb50bb15370cdc0, 0x3fed797a49ce246f),
    (0x3fe48f9188e2299c, 0x3ffe6ba0cde5de5f),
    (0xbfc956a03aa16f10, 0x3fea40c3c924a0b5),
    (0xbfa15519d45e1ad8, 0x3feeef529787d937),
    (0x4032a1a1d0a6ef30, 0x419d6f015ffa2511),
    (0xc0321188b7142daa, 0x3e4e8a7f5e8aab51),
    (0xbfea6a9e3ae598fc, 0x3fdc085896397837),
    (0x40022dbf4b148fa0, 0x402367737fceca23),
    (0x3fe6f66c642d33e8, 0x4000655044a3ebdf),
    (0xbfeafbe1f8866700, 0x3fdb8a36906a02bd),
    (0xbfe71e7e49234a58, 0x3fdf1341b2a745e1),
    (0x3fd226cf9f2453f0, 0x3ff53f300b34d2cb),
    (0x40298f01c14bd698, 0x4115a7c10b463be5),
    (0x3fd0dc6f99500818, 0x3ff4d29b8c2c4ceb),
    (0xc038c8d9922d3244, 0x3db2f0d70f92b78f),
    (0xc01202504f70972b, 0x3f86b32b21f3518b),
    (0xbfd0ce42b8cfcda0, 0x3fe89c1f1a645f35),
    (0x4024b0f70263a20c, 0x40de6438deb643c1),
    (0xc022ab359ee72460, 0x3f1727f26e758595),
    (0x3fee5fae8b5b6650, 0x4004ab313d62236f),
];

/// `(x, y, glibc's xʸ)` where glibc's FMA build of `pow` is not correctly rounded, or differs
/// from its build without FMA (the first three, Bell terms' `pow(u, 2)`).
const POW_PROBES: [(u64, u64, u64); 16] = [
    (0x3ff79ab6418fc9a2, 0x4000000000000000, 0x40016951fc83c417),
    (0x3fdfe0a72650e5e0, 0x4000000000000000, 0x3fcfc16d01be420f),
    (0x401368a3e587005c, 0x4000000000000000, 0x40378b319a575d5b),
    (0x401386ab567b4a15, 0x4000000000000000, 0x4037d4446a782b69),
    (0x400c212b6d764eff, 0x4008000000000000, 0x4045bc8a23c8992a),
    (0x3fe6a8682ea511fd, 0x4004000000000000, 0x3fdaffcd205e2a5e),
    (0x400d486fde589da0, 0x4018000000000000, 0x40a2ca62082be88a),
    (0x3ffd2edfa8a93d2d, 0x4004000000000000, 0x4011f8bfd1ad003e),
    (0x400aa41529729552, 0x4004000000000000, 0x40343cb5734228de),
    (0x3ffd1efd1eb80e16, 0x4010000000000000, 0x4025f2788f5f9a3f),
    (0x3fc12be368b6a3ec, 0x4018000000000000, 0x3ed872a4899844b3),
    (0x40016c80e2dbb846, 0x4000000000000000, 0x4012f971b217b818),
    (0x400f5d415f6141f4, 0x4000000000000000, 0x402ebdbe6d4c61af),
    (0x3fef0129ea132e04, 0x4004000000000000, 0x3fed91b225c0ba61),
    (0x3ff29fc948b2a707, 0x3ffb333333333333, 0x3ff4b69262c20186),
    (0x3fd24c3f2ec9a0d0, 0x4008000000000000, 0x3f97ee50f63e58d5),
];

/// Whether the fast path uses the port of `exp`: on x86-64 with FMA (each fused operation is
/// then one instruction), and when it reproduces this host's `exp` on [`EXP_PROBES`]. Checked
/// once per process.
pub(crate) fn exp_matches_host() -> bool {
    static MATCHES: OnceLock<bool> = OnceLock::new();
    *MATCHES.get_or_init(|| {
        fma_available()
            && EXP_PROBES.iter().all(|&(x, _)| {
                let x = f64::from_bits(x);
                exp(x).to_bits() == x.exp().to_bits()
            })
    })
}

/// `(x, glibc's log x)` where glibc's FMA build of `log` is not correctly rounded and its
/// build without FMA is: the near-1 path, then the table path.
const LOG_PROBES: [(u64, u64); 24] = [
    (0x3ff05785bcc75b26, 0x3f95a66da6e57153),
    (0x3feeec6cf8f2b024, 0xbfa1850e8d725fdc),
    (0x3ff0ec0d5649c133, 0x3facb006840913f8),
    (0x3fee3378478f7e8d, 0xbfad9fb46ecc0782),
    (0x3fee98d5b8d0962a, 0xbfa6f46d1ad90f33),
    (0x3ff0eccccd77e247, 0x3facc6a70f85c7a0),
    (0x3ff0deb173148d3b, 0x3fab1b3565ad1207),
    (0x3feedd6bb8cf5f79, 0xbfa27dba5c87aa69),
    (0x3ff05cf31cb2e845, 0x3f96fa48f001a81e),
    (0x3ff0d3a24667c7c3, 0x3fa9cb2143bc0b44),
    (0x3fee25d639e7ad24, 0xbfae8707b5dffa43),
    (0x3ff0aa32ebf09b26, 0x3fa4d8401203534d),
    (0x3ff83ad1ab8b812c, 0x3fda8f3eb9b232cc),
    (0x3ff5d6058afb1afe, 0x3fd3e6f83f5c8533),
    (0x3ff25fb881a52d60, 0x3fc1b538cb7231a9),
    (0x3ff8fb1f5f41b425, 0x3fdc837a12d91db2),
    (0x3fdff39e7d993300, 0xbfe63aa6e724d2b0),
    (0x3fe8ff3a8f32bdda, 0xbfcf9d0f61ae76bd),
    (0x4002d1da14704309, 0x3feb5ff6fcb449b7),
    (0x3ff20c48bd1f4c15, 0x3fbed58118400838),
    (0x3ff22bd214941425, 0x3fc049a7cf934489),
    (0x3fecd592b154fc0a, 0xbfbaaaf881a38c19),
    (0x3fd77305ca47b2e0, 0xbff0108e7cd8e5cb),
    (0x400db6f14ce42e80, 0x3ff4fec2ee9a8b03),
];

/// [`exp_matches_host`] for `log`, on [`LOG_PROBES`].
pub(crate) fn log_matches_host() -> bool {
    static MATCHES: OnceLock<bool> = OnceLock::new();
    *MATCHES.get_or_init(|| {
        fma_available()
            && LOG_PROBES.iter().all(|&(x, _)| {
                let x = f64::from_bits(x);
                log(x).to_bits() == x.ln().to_bits()
            })
    })
}

/// [`exp_matches_host`] for `pow`, on [`POW_PROBES`], where the CPU also has AVX2 (the fast
/// path runs it four lanes at a time).
pub(crate) fn pow_matches_host() -> bool {
    static MATCHES: OnceLock<bool> = OnceLock::new();
    *MATCHES.get_or_init(|| {
        fma_available()
            && avx2_available()
            && POW_PROBES.iter().all(|&(x, y, _)| {
                let (x, y) = (f64::from_bits(x), f64::from_bits(y));
                pow(x, y).to_bits() == x.powf(y).to_bits()
            })
    })
}

#[cfg(target_arch = "x86_64")]
fn fma_available() -> bool {
    std::arch::is_x86_feature_detected!("fma")
}

#[cfg(not(target_arch = "x86_64"))]
fn fma_available() -> bool {
    false
}

#[cfg(target_arch = "x86_64")]
fn avx2_available() -> bool {
    std::arch::is_x86_feature_detected!("avx2")
}

#[cfg(not(target_arch = "x86_64"))]
fn avx2_available() -> bool {
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Everywhere (`mul_add` is exactly rounded on every target): the port gives glibc's
    /// results on the probes, recorded from glibc 2.36's FMA build.
    #[test]
    fn ports_give_glibc_fma_results_on_the_probes() {
        for &(x, want) in &EXP_PROBES {
            let x = f64::from_bits(x);
            assert_eq!(exp(x).to_bits(), want, "exp({x:e})");
        }
        for &(x, want) in &LOG_PROBES {
            let x = f64::from_bits(x);
            assert_eq!(log(x).to_bits(), want, "log({x:e})");
        }
        for &(x, y, want) in &POW_PROBES {
            let (x, y) = (f64::from_bits(x), f64::from_bits(y));
            assert_eq!(pow(x, y).to_bits(), want, "pow({x:e}, {y})");
        }
    }

    /// The ports are in use on the machine the conformance and speed figures come from, so
    /// this test cannot pass there by skipping the comparison below.
    #[test]
    #[cfg(all(target_arch = "x86_64", target_os = "linux", target_env = "gnu"))]
    fn ports_are_used_on_x86_64_glibc_with_fma() {
        if fma_available() && avx2_available() {
            assert!(exp_matches_host());
            assert!(log_matches_host());
            assert!(pow_matches_host());
        }
    }

    /// Against the host's libm on a million inputs, both in the ported range and out of it
    /// (where the port calls libm), wherever the fast path uses the port.
    /// xorshift64*: reproducible, no dependency.
    fn random_bits(state: &mut u64) -> u64 {
        *state ^= *state >> 12;
        *state ^= *state << 25;
        *state ^= *state >> 27;
        state.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    fn unit(b: u64) -> f64 {
        (b >> 11) as f64 / (1u64 << 53) as f64
    }

    /// The same bits, or both NaN (libm's NaN payloads are not part of the result).
    fn assert_same(got: f64, want: f64, what: impl Fn() -> String) {
        let same = got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan());
        assert!(same, "{} = {got:e}, libm {want:e}", what());
    }

    #[test]
    fn exp_port_matches_the_host_libm() {
        if !exp_matches_host() {
            return;
        }
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = || random_bits(&mut state);
        for i in 0..1_000_000 {
            let b = next();
            let x = match i % 4 {
                0 => 100.0 * unit(b) - 50.0,
                1 => 2.0 * unit(b) - 1.0,
                2 => (70.0 * unit(b) - 60.0).exp2() * if b & 1 == 0 { 1.0 } else { -1.0 },
                _ => f64::from_bits(b),
            };
            assert_same(exp(x), x.exp(), || format!("exp({x:e})"));
        }
    }

    /// Against the host's `log` on a million inputs: a Sigmoid term's inverse arguments
    /// 1/μ − 1, both paths' windows, wide magnitudes, 1, and random bits (libm's part).
    #[test]
    fn log_port_matches_the_host_libm() {
        if !log_matches_host() {
            return;
        }
        let mut state = 0xbb67_ae85_84ca_a73b_u64;
        let mut next = || random_bits(&mut state);
        for i in 0..1_000_000 {
            let a = next();
            let x = match i % 5 {
                0 if i % 500 == 0 => 1.0,
                0 => 1.0 / unit(a) - 1.0,
                1 => 0.9 + 0.2 * unit(a),
                2 => 10.0 * unit(a),
                3 => (1200.0 * unit(a) - 600.0).exp2(),
                _ => f64::from_bits(a),
            };
            assert_same(log(x), x.ln(), || format!("log({x:e})"));
        }
    }

    /// Against the host's `pow` on a million inputs: Bell terms' `pow(|t|, 2b)`, x near 1,
    /// wide magnitudes, and random bits (mostly outside the ported range, calling libm).
    #[test]
    fn pow_port_matches_the_host_libm() {
        if !pow_matches_host() {
            return;
        }
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || random_bits(&mut state);
        for i in 0..1_000_000 {
            let (a, b) = (next(), next());
            let (x, y) = match i % 5 {
                // A Bell term at its centre, and pow(1, y).
                0 if i % 500 == 0 => (0.0, 20.0 * unit(b) - 10.0),
                1 if i % 500 == 1 => (1.0, 20.0 * unit(b) - 10.0),
                0 | 1 => (
                    (10.0 * unit(a) - 5.0).abs(),
                    f64::from(2 * (1 + (b % 4) as u32)),
                ),
                2 => (1.0 + (unit(a) - 0.5) * 1e-6, 40.0 * unit(b) - 20.0),
                3 => ((1200.0 * unit(a) - 600.0).exp2(), 8.0 * unit(b) - 4.0),
                _ => (f64::from_bits(a), f64::from_bits(b)),
            };
            assert_same(pow(x, y), x.powf(y), || format!("pow({x:e}, {y:e})"));
        }
    }

    /// The packed ports (two lanes) against the host's libm, lane by lane, on a million pairs
    /// of the inputs above: each lane in range is libm's result, and the lanes flagged out of
    /// range are exactly those where the scalar port calls libm.
    #[test]
    #[cfg(target_arch = "x86_64")]
    fn packed_ports_match_the_host_libm() {
        if exp_matches_host() && pow_matches_host() {
            // SAFETY: both checked that the CPU has FMA, and the second AVX2.
            unsafe { check_packed_ports() }
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn check_packed_ports() {
        use std::arch::x86_64::*;
        let lanes = |v: __m128d| [_mm_cvtsd_f64(v), _mm_cvtsd_f64(_mm_unpackhi_pd(v, v))];
        let flags = |v: __m128d| [_mm_movemask_pd(v) & 1 != 0, _mm_movemask_pd(v) & 2 != 0];
        let mut state = 0x6a09_e667_f3bc_c909_u64;
        let mut next = || random_bits(&mut state);
        for i in 0..1_000_000 {
            let (a, b, c) = (next(), next(), next());
            let x = match i % 4 {
                0 => [-0.5 * (50.0 * unit(a)).powi(2), 50.0 * unit(b) - 25.0],
                1 => [2.0 * unit(a) - 1.0, -(1200.0 * unit(b)).sqrt()],
                2 => [
                    (70.0 * unit(a) - 60.0).exp2(),
                    -(20.0 * unit(b) - 10.0).exp2(),
                ],
                _ => [f64::from_bits(a), f64::from_bits(b)],
            };
            let (e, out) = exp::exp_in_range_x2(_mm_set_pd(x[1], x[0]));
            for ((e, out), x) in lanes(e).into_iter().zip(flags(out)).zip(x) {
                assert_eq!(out, !exp::in_range(x), "exp range of {x:e}");
                assert!(
                    out || e.to_bits() == x.exp().to_bits(),
                    "exp({x:e}) = {e:e}"
                );
            }
            let u = match i % 4 {
                // A Bell term at its centre, and pow(1, y).
                0 if i % 400 == 0 => [0.0, 1.0],
                1 if i % 400 == 1 => [1.0, 0.0],
                0 | 1 => [(10.0 * unit(a) - 5.0).abs(), (10.0 * unit(b) - 5.0).abs()],
                2 => [
                    1.0 + (unit(a) - 0.5) * 1e-6,
                    (1200.0 * unit(b) - 600.0).exp2(),
                ],
                _ => [f64::from_bits(a), f64::from_bits(b)],
            };
            let y = [
                f64::from(2 * (1 + (c % 4) as u32)),
                40.0 * unit(c) - 20.0,
                f64::from(1 + ((c >> 8) % 7) as u32) + 0.5,
                8.0 * unit(a ^ c) - 4.0,
            ];
            if !y.iter().all(|&y| pow::exponent_in_range(y)) {
                continue;
            }
            let u = [u[0], u[1], u[1], u[0]];
            let set = |v: [f64; 4]| _mm256_set_pd(v[3], v[2], v[1], v[0]);
            let (p, out) = pow::pow_in_common_range_x4(set(u), set(y));
            let (low, high) = (_mm256_castpd256_pd128(p), _mm256_extractf128_pd::<1>(p));
            let p = [lanes(low), lanes(high)].concat();
            let out = _mm256_movemask_pd(out);
            for (k, (u, y)) in u.into_iter().zip(y).enumerate() {
                let out = out & (1 << k) != 0;
                assert_eq!(
                    out,
                    pow::pow_in_common_range(u, y).is_none(),
                    "pow range of {u:e}, {y}"
                );
                assert!(
                    out || p[k].to_bits() == u.powf(y).to_bits(),
                    "pow({u:e}, {y}) = {:e}",
                    p[k]
                );
            }
        }
    }
}
