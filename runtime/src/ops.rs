//! Degree arithmetic in Q8.24: t-norms, s-norms, hedges. Every function is total (no panic,
//! no overflow) for degrees in `0..=ONE`, and clamps anything larger to `ONE` first.

/// A membership degree in Q8.24: `0` is 0.0, [`ONE`] is 1.0. 24 fractional bits keep the
/// error of a ratio of small degrees (COG, COGS) and of `somewhat` (√μ) near 0 far below the
/// 0.1 % accuracy bar; products fit `u64`.
pub type Mu = u32;

/// 1.0 as a [`Mu`].
pub const ONE: Mu = 1 << 24;

const HALF_LSB: u64 = 1 << 23;

/// `AND` / `ACT` operators, as stored in the tables.
pub mod tnorm {
    /// `MIN`.
    pub const MIN: u8 = 0;
    /// `PROD`.
    pub const PROD: u8 = 1;
    /// `BDIF`: max(0, a + b − 1).
    pub const BDIF: u8 = 2;
}

/// `OR` / `ACCU` operators, as stored in the tables.
pub mod snorm {
    /// `MAX`.
    pub const MAX: u8 = 0;
    /// `ASUM` (probabilistic sum a + b − ab).
    pub const ASUM: u8 = 1;
    /// `BSUM`: min(1, a + b).
    pub const BSUM: u8 = 2;
    /// `NSUM`: (a + b) / max(1, a + b), which for degrees in [0, 1] equals `BSUM`.
    pub const NSUM: u8 = 3;
    /// `SUM`: a + b, unbounded; only for a weighted (COGS) output, which reads the sum as is.
    pub const SUM: u8 = 4;
}

#[inline(always)]
const fn clamp(a: Mu) -> u64 {
    if a > ONE { ONE as u64 } else { a as u64 }
}

/// a·b, rounded to nearest.
#[inline(always)]
pub const fn mul(a: Mu, b: Mu) -> Mu {
    ((clamp(a) * clamp(b) + HALF_LSB) >> 24) as Mu
}

/// A t-norm by its code ([`tnorm`]); unknown codes act as `MIN`.
#[inline(always)]
pub const fn and(op: u8, a: Mu, b: Mu) -> Mu {
    if op == tnorm::MIN {
        return if a < b { a } else { b };
    }
    let (a, b) = (clamp(a), clamp(b));
    match op {
        tnorm::PROD => ((a * b + HALF_LSB) >> 24) as Mu,
        tnorm::BDIF => (a + b).saturating_sub(ONE as u64) as Mu,
        _ => (if a < b { a } else { b }) as Mu,
    }
}

/// An s-norm by its code ([`snorm`]); unknown codes act as `MAX`.
#[inline(always)]
pub const fn or(op: u8, a: Mu, b: Mu) -> Mu {
    if op == snorm::MAX {
        return if a > b { a } else { b };
    }
    let (a, b) = (clamp(a), clamp(b));
    match op {
        snorm::ASUM => (a + b - ((a * b + HALF_LSB) >> 24)) as Mu,
        snorm::BSUM | snorm::NSUM => {
            let s = a + b;
            (if s > ONE as u64 { ONE as u64 } else { s }) as Mu
        }
        _ => (if a > b { a } else { b }) as Mu,
    }
}

/// 1 − a.
#[inline(always)]
pub const fn not(a: Mu) -> Mu {
    (ONE as u64 - clamp(a)) as Mu
}

/// Hedge codes, as stored in the rule programs.
pub mod hedge {
    /// `NOT`: 1 − μ.
    pub const NOT: u8 = 0;
    /// `very`: μ².
    pub const VERY: u8 = 1;
    /// `somewhat`: √μ.
    pub const SOMEWHAT: u8 = 2;
    /// `extremely`: fuzzylite's contrast, 2μ² below ½ and 1 − 2(1 − μ)² above (the
    /// interpreter's definition).
    pub const EXTREMELY: u8 = 3;
    /// `seldom`: √(μ/2) below ½, 1 − √((1−μ)/2) above.
    pub const SELDOM: u8 = 4;
    /// `any`: 1.
    pub const ANY: u8 = 5;
}

/// Applies a hedge by its code ([`hedge`]); unknown codes leave μ unchanged.
#[inline]
pub const fn apply_hedge(h: u8, a: Mu) -> Mu {
    let a32 = clamp(a);
    match h {
        hedge::NOT => not(a),
        hedge::VERY => mul(a, a),
        hedge::SOMEWHAT => (a32 << 24).isqrt() as Mu,
        hedge::EXTREMELY => {
            if a32 <= (ONE as u64) / 2 {
                2 * mul(a, a)
            } else {
                let d = (ONE as u64 - a32) as Mu;
                ONE - 2 * mul(d, d)
            }
        }
        hedge::SELDOM => {
            if a32 <= (ONE as u64) / 2 {
                (a32 << 23).isqrt() as Mu
            } else {
                (ONE as u64 - ((ONE as u64 - a32) << 23).isqrt()) as Mu
            }
        }
        hedge::ANY => ONE,
        _ => a,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn norms_at_the_corners() {
        for op in [tnorm::MIN, tnorm::PROD, tnorm::BDIF] {
            assert_eq!(and(op, ONE, ONE), ONE);
            assert_eq!(and(op, 0, ONE), 0);
            assert_eq!(and(op, ONE, 1234), 1234);
        }
        for op in [snorm::MAX, snorm::ASUM, snorm::BSUM, snorm::NSUM] {
            assert_eq!(or(op, 0, 0), 0);
            assert_eq!(or(op, ONE, 0), ONE);
            assert_eq!(or(op, 0, 1234), 1234);
            assert_eq!(or(op, ONE, ONE), ONE);
        }
        assert_eq!(and(tnorm::PROD, ONE / 2, ONE / 2), ONE / 4);
        assert_eq!(and(tnorm::BDIF, ONE / 2, ONE / 4), 0);
        assert_eq!(or(snorm::ASUM, ONE / 2, ONE / 2), ONE / 4 * 3);
        assert_eq!(or(snorm::BSUM, ONE / 2, ONE / 4 * 3), ONE);
    }

    #[test]
    fn hedges() {
        let half = ONE / 2;
        assert_eq!(apply_hedge(hedge::NOT, half / 2), ONE / 4 * 3);
        assert_eq!(apply_hedge(hedge::VERY, half), ONE / 4);
        assert_eq!(apply_hedge(hedge::EXTREMELY, half), half);
        assert_eq!(apply_hedge(hedge::EXTREMELY, ONE / 4), ONE / 8);
        assert_eq!(apply_hedge(hedge::EXTREMELY, ONE / 4 * 3), ONE / 8 * 7);
        assert_eq!(apply_hedge(hedge::EXTREMELY, ONE), ONE);
        assert_eq!(apply_hedge(hedge::SOMEWHAT, ONE / 4), half);
        assert_eq!(apply_hedge(hedge::SOMEWHAT, ONE), ONE);
        assert_eq!(apply_hedge(hedge::SELDOM, half), half);
        assert_eq!(apply_hedge(hedge::SELDOM, ONE), ONE);
        assert_eq!(apply_hedge(hedge::SELDOM, 0), 0);
        assert_eq!(apply_hedge(hedge::ANY, 0), ONE);
    }
}
