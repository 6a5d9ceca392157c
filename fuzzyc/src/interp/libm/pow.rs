//! glibc's `pow` (2.28 and later: the ARM optimized-routines algorithm, also musl's), operation
//! for operation as glibc's FMA build `__ieee754_pow_fma` computes it (glibc's ifunc picks that
//! build on every x86-64 with FMA; the contractions below are read off its disassembly in
//! glibc 2.36). `f64::mul_add` is one exactly rounded multiply-add whatever the target, so this
//! gives that build's results everywhere; it is fast where it is inlined into code compiled
//! with FMA (see [`super`]).
//!
//! glibc computes xʸ as exp(y·log x), with log x in double-double (a 128-entry table and a
//! degree-7 polynomial) and the exp of [`exp`](mod@super::exp) taking the low part as a
//! correction.
//! Only the common range is ported: x positive, normal and finite, 2⁻⁶⁵ ≤ |y| < 2⁶³, and
//! |y·log x| < 512 (y·log x as rounded in glibc's double-double), so that the result
//! lies in about [2⁻⁷³⁸, 2⁷³⁸]. Everything else calls libm: x −0, negative, infinite or NaN,
//! y tiny, huge, infinite or NaN, and results that may overflow or underflow, where glibc
//! takes its special-case paths; and subnormal x, which glibc scales first, rare enough to
//! leave to it. Two short detours of glibc's are ported: x = +0 (a Bell term at its centre:
//! +0 for y > 0, +∞ for y < 0) and |y·log x| < 2⁻⁵⁴ (x = 1: 1 + y·log x). In the Bell term's
//! pow(u, 2b), u = |(x − c)/w|, that leaves to libm only u subnormal or beyond e^(±256/b).
//!
//! Checked bit for bit against this glibc's `pow` on 5·10⁹ random inputs, about half of them in
//! this range (the last 10⁹ with the two detours): Bell terms' pow(|t|, 2b), x in (0, 10],
//! log-uniform and near 1, random bits, the range's edges, zeros and negatives.

use super::exp::{C2, C3, C4, C5, INV_LN2_N, NEG_LN2_HI_N, NEG_LN2_LO_N, SHIFT, TAB};

/// ln 2 split for k·ln 2 in double-double: `__pow_log_data.ln2hi` (its low 11 bits are zero,
/// so `k·LN2_HI` is exact for every exponent k) and `__pow_log_data.ln2lo`.
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fefa_3800);
const LN2_LO: f64 = f64::from_bits(0x3d2e_f357_93c7_6730);

/// `__pow_log_data.poly[0..7]`: log(1 + r) ≈ r + A0·r² + A0·r³·(A1 + A2·r + A0·r²·(A3 + A4·r +
/// A0·r²·(A5 + A6·r))) with A0 = −1/2, each coefficient divided by the power of A0 in front of
/// it (A1 ≈ −2/3 gives r³/3, A3 ≈ 4/5 gives r⁵/5).
const A0: f64 = f64::from_bits(0xbfe0_0000_0000_0000);
const A1: f64 = f64::from_bits(0xbfe5_5555_5555_5560);
const A2: f64 = f64::from_bits(0x3fe0_0000_0000_0006);
const A3: f64 = f64::from_bits(0x3fe9_9999_9959_554e);
const A4: f64 = f64::from_bits(0xbfe5_5555_5529_a47a);
const A5: f64 = f64::from_bits(0xbff2_495b_9b48_45e9);
const A6: f64 = f64::from_bits(0x3ff0_002b_8b26_3fc3);

/// The bits of 0x1.69555p−1 ≈ 0.7071 (glibc's `OFF`): x is split as 2ᵏ·z with z in
/// [OFF, 2·OFF), so that log z is small on both sides of 1.
const OFF: u64 = 0x3fe6_9555_0000_0000;

/// `__pow_log_data.tab` without its `pad` field, as bits of {invc, logc, logctail}: entry i
/// covers the z whose top mantissa bits (after subtracting [`OFF`]) are i; 1/c is a short
/// number (j/128 or j/256) close to 1/z, so z·invc − 1 is exact, and log c = logc + logctail.
/// Read from glibc 2.36 (`x/521gx &__pow_log_data` in gdb), the same values as
/// optimized-routines' `pow_log_data.c`.
const LOG_TAB: [[u64; 3]; 128] = [
    [0x3ff6a00000000000, 0xbfd62c82f2b9c800, 0x3cfab42428375680],
    [0x3ff6800000000000, 0xbfd5d1bdbf580800, 0xbd1ca508d8e0f720],
    [0x3ff6600000000000, 0xbfd5767717455800, 0xbd2362a4d5b6506d],
    [0x3ff6400000000000, 0xbfd51aad872df800, 0xbce684e49eb067d5],
    [0x3ff6200000000000, 0xbfd4be5f95777800, 0xbd041b6993293ee0],
    [0x3ff6000000000000, 0xbfd4618bc21c6000, 0x3d13d82f484c84cc],
    [0x3ff5e00000000000, 0xbfd404308686a800, 0x3cdc42f3ed820b3a],
    [0x3ff5c00000000000, 0xbfd3a64c55694800, 0x3d20b1c686519460],
    [0x3ff5a00000000000, 0xbfd347dd9a988000, 0x3d25594dd4c58092],
    [0x3ff5800000000000, 0xbfd2e8e2bae12000, 0x3d267b1e99b72bd8],
    [0x3ff5600000000000, 0xbfd2895a13de8800, 0x3d15ca14b6cfb03f],
    [0x3ff5600000000000, 0xbfd2895a13de8800, 0x3d15ca14b6cfb03f],
    [0x3ff5400000000000, 0xbfd22941fbcf7800, 0xbd165a242853da76],
    [0x3ff5200000000000, 0xbfd1c898c1699800, 0xbd1fafbc68e75404],
    [0x3ff5000000000000, 0xbfd1675cababa800, 0x3d1f1fc63382a8f0],
    [0x3ff4e00000000000, 0xbfd1058bf9ae4800, 0xbd26a8c4fd055a66],
    [0x3ff4c00000000000, 0xbfd0a324e2739000, 0xbd0c6bee7ef4030e],
    [0x3ff4a00000000000, 0xbfd0402594b4d000, 0xbcf036b89ef42d7f],
    [0x3ff4a00000000000, 0xbfd0402594b4d000, 0xbcf036b89ef42d7f],
    [0x3ff4800000000000, 0xbfcfb9186d5e4000, 0x3d0d572aab993c87],
    [0x3ff4600000000000, 0xbfcef0adcbdc6000, 0x3d2b26b79c86af24],
    [0x3ff4400000000000, 0xbfce27076e2af000, 0xbd172f4f543fff10],
    [0x3ff4200000000000, 0xbfcd5c216b4fc000, 0x3d21ba91bbca681b],
    [0x3ff4000000000000, 0xbfcc8ff7c79aa000, 0x3d27794f689f8434],
    [0x3ff4000000000000, 0xbfcc8ff7c79aa000, 0x3d27794f689f8434],
    [0x3ff3e00000000000, 0xbfcbc286742d9000, 0x3d194eb0318bb78f],
    [0x3ff3c00000000000, 0xbfcaf3c94e80c000, 0x3cba4e633fcd9066],
    [0x3ff3a00000000000, 0xbfca23bc1fe2b000, 0xbd258c64dc46c1ea],
    [0x3ff3a00000000000, 0xbfca23bc1fe2b000, 0xbd258c64dc46c1ea],
    [0x3ff3800000000000, 0xbfc9525a9cf45000, 0xbd2ad1d904c1d4e3],
    [0x3ff3600000000000, 0xbfc87fa06520d000, 0x3d2bbdbf7fdbfa09],
    [0x3ff3400000000000, 0xbfc7ab890210e000, 0x3d2bdb9072534a58],
    [0x3ff3400000000000, 0xbfc7ab890210e000, 0x3d2bdb9072534a58],
    [0x3ff3200000000000, 0xbfc6d60fe719d000, 0xbd10e46aa3b2e266],
    [0x3ff3000000000000, 0xbfc5ff3070a79000, 0xbd1e9e439f105039],
    [0x3ff3000000000000, 0xbfc5ff3070a79000, 0xbd1e9e439f105039],
    [0x3ff2e00000000000, 0xbfc526e5e3a1b000, 0xbd20de8b90075b8f],
    [0x3ff2c00000000000, 0xbfc44d2b6ccb8000, 0x3d170cc16135783c],
    [0x3ff2c00000000000, 0xbfc44d2b6ccb8000, 0x3d170cc16135783c],
    [0x3ff2a00000000000, 0xbfc371fc201e9000, 0x3cf178864d27543a],
    [0x3ff2800000000000, 0xbfc29552f81ff000, 0xbd248d301771c408],
    [0x3ff2600000000000, 0xbfc1b72ad52f6000, 0xbd2e80a41811a396],
    [0x3ff2600000000000, 0xbfc1b72ad52f6000, 0xbd2e80a41811a396],
    [0x3ff2400000000000, 0xbfc0d77e7cd09000, 0x3d0a699688e85bf4],
    [0x3ff2400000000000, 0xbfc0d77e7cd09000, 0x3d0a699688e85bf4],
    [0x3ff2200000000000, 0xbfbfec9131dbe000, 0xbd2575545ca333f2],
    [0x3ff2000000000000, 0xbfbe27076e2b0000, 0x3d2a342c2af0003c],
    [0x3ff2000000000000, 0xbfbe27076e2b0000, 0x3d2a342c2af0003c],
    [0x3ff1e00000000000, 0xbfbc5e548f5bc000, 0xbd1d0c57585fbe06],
    [0x3ff1c00000000000, 0xbfba926d3a4ae000, 0x3d253935e85baac8],
    [0x3ff1c00000000000, 0xbfba926d3a4ae000, 0x3d253935e85baac8],
    [0x3ff1a00000000000, 0xbfb8c345d631a000, 0x3d137c294d2f5668],
    [0x3ff1a00000000000, 0xbfb8c345d631a000, 0x3d137c294d2f5668],
    [0x3ff1800000000000, 0xbfb6f0d28ae56000, 0xbd269737c93373da],
    [0x3ff1600000000000, 0xbfb51b073f062000, 0x3d1f025b61c65e57],
    [0x3ff1600000000000, 0xbfb51b073f062000, 0x3d1f025b61c65e57],
    [0x3ff1400000000000, 0xbfb341d7961be000, 0x3d2c5edaccf913df],
    [0x3ff1400000000000, 0xbfb341d7961be000, 0x3d2c5edaccf913df],
    [0x3ff1200000000000, 0xbfb16536eea38000, 0x3d147c5e768fa309],
    [0x3ff1000000000000, 0xbfaf0a30c0118000, 0x3d2d599e83368e91],
    [0x3ff1000000000000, 0xbfaf0a30c0118000, 0x3d2d599e83368e91],
    [0x3ff0e00000000000, 0xbfab42dd71198000, 0x3d1c827ae5d6704c],
    [0x3ff0e00000000000, 0xbfab42dd71198000, 0x3d1c827ae5d6704c],
    [0x3ff0c00000000000, 0xbfa77458f632c000, 0xbd2cfc4634f2a1ee],
    [0x3ff0c00000000000, 0xbfa77458f632c000, 0xbd2cfc4634f2a1ee],
    [0x3ff0a00000000000, 0xbfa39e87b9fec000, 0x3cf502b7f526feaa],
    [0x3ff0a00000000000, 0xbfa39e87b9fec000, 0x3cf502b7f526feaa],
    [0x3ff0800000000000, 0xbf9f829b0e780000, 0xbd2980267c7e09e4],
    [0x3ff0800000000000, 0xbf9f829b0e780000, 0xbd2980267c7e09e4],
    [0x3ff0600000000000, 0xbf97b91b07d58000, 0xbd288d5493faa639],
    [0x3ff0400000000000, 0xbf8fc0a8b0fc0000, 0xbcdf1e7cf6d3a69c],
    [0x3ff0400000000000, 0xbf8fc0a8b0fc0000, 0xbcdf1e7cf6d3a69c],
    [0x3ff0200000000000, 0xbf7fe02a6b100000, 0xbd19e23f0dda40e4],
    [0x3ff0200000000000, 0xbf7fe02a6b100000, 0xbd19e23f0dda40e4],
    [0x3ff0000000000000, 0x0000000000000000, 0x0000000000000000],
    [0x3ff0000000000000, 0x0000000000000000, 0x0000000000000000],
    [0x3fefc00000000000, 0x3f80101575890000, 0xbd10c76b999d2be8],
    [0x3fef800000000000, 0x3f90205658938000, 0xbd23dc5b06e2f7d2],
    [0x3fef400000000000, 0x3f98492528c90000, 0xbd2aa0ba325a0c34],
    [0x3fef000000000000, 0x3fa0415d89e74000, 0x3d0111c05cf1d753],
    [0x3feec00000000000, 0x3fa466aed42e0000, 0xbd2c167375bdfd28],
    [0x3fee800000000000, 0x3fa894aa149fc000, 0xbd197995d05a267d],
    [0x3fee400000000000, 0x3faccb73cdddc000, 0xbd1a68f247d82807],
    [0x3fee200000000000, 0x3faeea31c006c000, 0xbd0e113e4fc93b7b],
    [0x3fede00000000000, 0x3fb1973bd1466000, 0xbd25325d560d9e9b],
    [0x3feda00000000000, 0x3fb3bdf5a7d1e000, 0x3d2cc85ea5db4ed7],
    [0x3fed600000000000, 0x3fb5e95a4d97a000, 0xbd2c69063c5d1d1e],
    [0x3fed400000000000, 0x3fb700d30aeac000, 0x3cec1e8da99ded32],
    [0x3fed000000000000, 0x3fb9335e5d594000, 0x3d23115c3abd47da],
    [0x3fecc00000000000, 0x3fbb6ac88dad6000, 0xbd1390802bf768e5],
    [0x3feca00000000000, 0x3fbc885801bc4000, 0x3d2646d1c65aacd3],
    [0x3fec600000000000, 0x3fbec739830a2000, 0xbd2dc068afe645e0],
    [0x3fec400000000000, 0x3fbfe89139dbe000, 0xbd2534d64fa10afd],
    [0x3fec000000000000, 0x3fc1178e8227e000, 0x3d21ef78ce2d07f2],
    [0x3febe00000000000, 0x3fc1aa2b7e23f000, 0x3d2ca78e44389934],
    [0x3feba00000000000, 0x3fc2d1610c868000, 0x3d039d6ccb81b4a1],
    [0x3feb800000000000, 0x3fc365fcb0159000, 0x3cc62fa8234b7289],
    [0x3feb400000000000, 0x3fc4913d8333b000, 0x3d25837954fdb678],
    [0x3feb200000000000, 0x3fc527e5e4a1b000, 0x3d2633e8e5697dc7],
    [0x3feae00000000000, 0x3fc6574ebe8c1000, 0x3d19cf8b2c3c2e78],
    [0x3feac00000000000, 0x3fc6f0128b757000, 0xbd25118de59c21e1],
    [0x3feaa00000000000, 0x3fc7898d85445000, 0xbd1c661070914305],
    [0x3fea600000000000, 0x3fc8beafeb390000, 0xbd073d54aae92cd1],
    [0x3fea400000000000, 0x3fc95a5adcf70000, 0x3d07f22858a0ff6f],
    [0x3fea000000000000, 0x3fca93ed3c8ae000, 0xbd28724350562169],
    [0x3fe9e00000000000, 0x3fcb31d8575bd000, 0xbd0c358d4eace1aa],
    [0x3fe9c00000000000, 0x3fcbd087383be000, 0xbd2d4bc4595412b6],
    [0x3fe9a00000000000, 0x3fcc6ffbc6f01000, 0xbcf1ec72c5962bd2],
    [0x3fe9600000000000, 0x3fcdb13db0d49000, 0xbd2aff2af715b035],
    [0x3fe9400000000000, 0x3fce530effe71000, 0x3cc212276041f430],
    [0x3fe9200000000000, 0x3fcef5ade4dd0000, 0xbcca211565bb8e11],
    [0x3fe9000000000000, 0x3fcf991c6cb3b000, 0x3d1bcbecca0cdf30],
    [0x3fe8c00000000000, 0x3fd07138604d5800, 0x3cf89cdb16ed4e91],
    [0x3fe8a00000000000, 0x3fd0c42d67616000, 0x3d27188b163ceae9],
    [0x3fe8800000000000, 0x3fd1178e8227e800, 0xbd2c210e63a5f01c],
    [0x3fe8600000000000, 0x3fd16b5ccbacf800, 0x3d2b9acdf7a51681],
    [0x3fe8400000000000, 0x3fd1bf99635a6800, 0x3d2ca6ed5147bdb7],
    [0x3fe8200000000000, 0x3fd214456d0eb800, 0x3d0a87deba46baea],
    [0x3fe7e00000000000, 0x3fd2bef07cdc9000, 0x3d2a9cfa4a5004f4],
    [0x3fe7c00000000000, 0x3fd314f1e1d36000, 0xbd28e27ad3213cb8],
    [0x3fe7a00000000000, 0x3fd36b6776be1000, 0x3d116ecdb0f177c8],
    [0x3fe7800000000000, 0x3fd3c25277333000, 0x3d183b54b606bd5c],
    [0x3fe7600000000000, 0x3fd419b423d5e800, 0x3d08e436ec90e09d],
    [0x3fe7400000000000, 0x3fd4718dc271c800, 0xbd2f27ce0967d675],
    [0x3fe7200000000000, 0x3fd4c9e09e173000, 0xbd2e20891b0ad8a4],
    [0x3fe7000000000000, 0x3fd522ae0738a000, 0x3d2ebe708164c759],
    [0x3fe6e00000000000, 0x3fd57bf753c8d000, 0x3d1fadedee5d40ef],
    [0x3fe6c00000000000, 0x3fd5d5bddf596000, 0xbd0a0b2a08a465dc],
];

/// xʸ, bit for bit as glibc's FMA build.
#[inline(always)]
pub(crate) fn pow(x: f64, y: f64) -> f64 {
    match pow_in_common_range(x, y) {
        Some(result) => result,
        None => libm_pow(x, y),
    }
}

/// xʸ as glibc's hot path computes it, or `None` outside the ported range (module docs); visible
/// to the crate so that tests can tell which inputs the port itself computes.
#[inline(always)]
pub(crate) fn pow_in_common_range(x: f64, y: f64) -> Option<f64> {
    let x_bits = x.to_bits();
    // glibc's first test: the biased exponent with the sign, 0x001..=0x7fe for positive normal
    // finite x; |y| in [2⁻⁶⁵, 2⁶³).
    let x_top = (x_bits >> 52) as u32;
    let y_top = ((y.to_bits() >> 52) & 0x7ff) as u32;
    if x_top.wrapping_sub(0x001) >= 0x7ff - 0x001 || y_top.wrapping_sub(0x3be) >= 0x43e - 0x3be {
        // +0 (a Bell term at its centre): glibc's +0 for y > 0, +∞ for y < 0.
        let of_zero = if y > 0.0 { 0.0 } else { f64::INFINITY };
        return (x_bits == 0 && y_top.wrapping_sub(0x3be) < 0x43e - 0x3be).then_some(of_zero);
    }
    let (log_hi, log_lo) = log_double_double(x_bits);
    // y·log x as ehi + elo: the rounding error of ehi is `__builtin_fma` in glibc's source,
    // and GCC fuses y·lo into the sum.
    let exp_hi = y * log_hi;
    let exp_lo = y.mul_add(log_lo, y.mul_add(log_hi, -exp_hi));
    exp_with_tail(exp_hi, exp_lo)
}

/// log x as hi + lo, for positive normal finite x given as bits: glibc's `log_inline`.
#[inline(always)]
fn log_double_double(x_bits: u64) -> (f64, f64) {
    // x = 2ᵏ·z, z in [OFF, 2·OFF); log x = k·ln 2 + log c + log(z/c).
    let tmp = x_bits.wrapping_sub(OFF);
    let index = ((tmp >> 45) % 128) as usize;
    let k = f64::from((tmp as i64 >> 52) as i32);
    let z = f64::from_bits(x_bits.wrapping_sub(tmp & (0xfff << 52)));
    let [inv_c, log_c, log_c_tail] = LOG_TAB[index].map(f64::from_bits);
    // Exact (`__builtin_fma` in glibc's source).
    let r = z.mul_add(inv_c, -1.0);
    // k·ln 2 + log c + r, and the rounding errors of the sums.
    let t1 = k.mul_add(LN2_HI, log_c);
    let t2 = t1 + r;
    let lo1 = k.mul_add(LN2_LO, log_c_tail);
    let lo2 = t1 - t2 + r;
    // Plus A0·r², the polynomial's largest term, in double-double.
    let ar = A0 * r;
    let ar2 = r * ar;
    let ar3 = r * ar2;
    let hi = t2 + ar2;
    // The rounding error of ar2 (`__builtin_fma`).
    let lo3 = ar.mul_add(r, -ar2);
    let lo4 = t2 - hi + ar2;
    // The rest of the polynomial, p = ar3·poly; GCC fuses p into the source's
    // lo = lo1 + lo2 + lo3 + lo4 + p, and every a·b + c inside poly.
    let poly = ar2.mul_add(
        ar2.mul_add(r.mul_add(A6, A5), r.mul_add(A4, A3)),
        r.mul_add(A2, A1),
    );
    let lo = ar3.mul_add(poly, lo1 + lo2 + lo3 + lo4);
    let log_hi = hi + lo;
    (log_hi, hi - log_hi + lo)
}

/// e^(x + tail), |tail| tiny: glibc's `exp_inline` in `pow` for positive results, the exp of
/// [`exp`](mod@super::exp) with `tail` added to the reduced argument, and glibc's 1 + x for
/// |x| < 2⁻⁵⁴. `None` for |x| ≥ 512 (or NaN), where glibc takes its overflow/underflow path
/// (`specialcase`).
#[inline(always)]
fn exp_with_tail(x: f64, tail: f64) -> Option<f64> {
    let abstop = ((x.to_bits() >> 52) & 0x7ff) as u32;
    if abstop < 0x3c9 {
        // |x| < 2⁻⁵⁴ (pow(1, y)): glibc's 1 + x, without the tail.
        return Some(1.0 + x);
    }
    if abstop >= 0x408 {
        return None;
    }
    // The same contractions as in `__ieee754_exp_fma` (`super::exp`); sign_bias is 0.
    let z = x.mul_add(INV_LN2_N, SHIFT);
    let ki = z.to_bits();
    let kd = z - SHIFT;
    let r = kd.mul_add(NEG_LN2_LO_N, kd.mul_add(NEG_LN2_HI_N, x)) + tail;
    let [scale_tail, scale] = TAB[(ki % 128) as usize];
    let scale = f64::from_bits(scale.wrapping_add(ki << 45));
    let r2 = r * r;
    let low = r2.mul_add(r.mul_add(C3, C2), r + f64::from_bits(scale_tail));
    let tmp = (r2 * r2).mul_add(r.mul_add(C5, C4), low);
    Some(scale.mul_add(tmp, scale))
}

/// The special cases, out of line.
#[cold]
#[inline(never)]
fn libm_pow(x: f64, y: f64) -> f64 {
    x.powf(y)
}

/// [`pow_in_common_range`] on four lanes at once, for y in its range (checked by the caller,
/// e.g. once for a constant exponent: [`exponent_in_range`]): the same operations lane by lane
/// (packed IEEE operations round each lane as the scalar ones do). Also returns, per lane, all
/// ones where x or the result is outside the ported range; those lanes hold garbage.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
pub(crate) fn pow_in_common_range_x4(
    x: std::arch::x86_64::__m256d,
    y: std::arch::x86_64::__m256d,
) -> (std::arch::x86_64::__m256d, std::arch::x86_64::__m256d) {
    use std::arch::x86_64::*;
    // x positive, normal and finite (NaN fails both tests), or +0.
    let x_bits = _mm256_castpd_si256(x);
    let zero = _mm256_castsi256_pd(_mm256_cmpeq_epi64(x_bits, _mm256_setzero_si256()));
    let x_out = _mm256_or_pd(
        _mm256_cmp_pd::<_CMP_NGE_UQ>(x, _mm256_set1_pd(f64::MIN_POSITIVE)),
        _mm256_cmp_pd::<_CMP_NLE_UQ>(x, _mm256_set1_pd(f64::MAX)),
    );
    let (log_hi, log_lo) = log_double_double_x4(x_bits);
    let exp_hi = _mm256_mul_pd(y, log_hi);
    let exp_lo = _mm256_fmadd_pd(y, log_lo, _mm256_fmsub_pd(y, log_hi, exp_hi));
    let (result, exp_out) = exp_with_tail_x4(exp_hi, exp_lo);
    // pow(+0, y) as in the scalar port.
    let of_zero = _mm256_blendv_pd(
        _mm256_set1_pd(f64::INFINITY),
        _mm256_setzero_pd(),
        _mm256_cmp_pd::<_CMP_GT_OQ>(y, _mm256_setzero_pd()),
    );
    (
        _mm256_blendv_pd(result, of_zero, zero),
        _mm256_andnot_pd(zero, _mm256_or_pd(x_out, exp_out)),
    )
}

/// Whether glibc's first test lets y through to its hot path: 2⁻⁶⁵ ≤ |y| < 2⁶³.
pub(crate) fn exponent_in_range(y: f64) -> bool {
    let y_top = ((y.to_bits() >> 52) & 0x7ff) as u32;
    y_top.wrapping_sub(0x3be) < 0x43e - 0x3be
}

/// [`log_double_double`] on four lanes.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn log_double_double_x4(
    x_bits: std::arch::x86_64::__m256i,
) -> (std::arch::x86_64::__m256d, std::arch::x86_64::__m256d) {
    use std::arch::x86_64::*;
    let tmp = _mm256_sub_epi64(x_bits, _mm256_set1_epi64x(OFF as i64));
    let tmps = lanes_i64(tmp);
    let entries = tmps.map(|t| LOG_TAB[((t >> 45) & 127) as usize]);
    let column = |j: usize| from_lanes_u64(entries.map(|e| e[j]));
    let (inv_c, log_c, log_c_tail) = (column(0), column(1), column(2));
    let k = from_lanes_f64(tmps.map(|t| f64::from((t >> 52) as i32)));
    let top_bits = _mm256_and_si256(tmp, _mm256_set1_epi64x((0xfff_u64 << 52) as i64));
    let z = _mm256_castsi256_pd(_mm256_sub_epi64(x_bits, top_bits));
    let r = _mm256_fmsub_pd(z, inv_c, _mm256_set1_pd(1.0));
    let t1 = _mm256_fmadd_pd(k, _mm256_set1_pd(LN2_HI), log_c);
    let t2 = _mm256_add_pd(t1, r);
    let lo1 = _mm256_fmadd_pd(k, _mm256_set1_pd(LN2_LO), log_c_tail);
    let lo2 = _mm256_add_pd(_mm256_sub_pd(t1, t2), r);
    let ar = _mm256_mul_pd(_mm256_set1_pd(A0), r);
    let ar2 = _mm256_mul_pd(r, ar);
    let ar3 = _mm256_mul_pd(r, ar2);
    let hi = _mm256_add_pd(t2, ar2);
    let lo3 = _mm256_fmsub_pd(ar, r, ar2);
    let lo4 = _mm256_add_pd(_mm256_sub_pd(t2, hi), ar2);
    let c = |a: f64| _mm256_set1_pd(a);
    let poly = _mm256_fmadd_pd(
        ar2,
        _mm256_fmadd_pd(
            ar2,
            _mm256_fmadd_pd(r, c(A6), c(A5)),
            _mm256_fmadd_pd(r, c(A4), c(A3)),
        ),
        _mm256_fmadd_pd(r, c(A2), c(A1)),
    );
    let lo_sum = _mm256_add_pd(_mm256_add_pd(_mm256_add_pd(lo1, lo2), lo3), lo4);
    let lo = _mm256_fmadd_pd(ar3, poly, lo_sum);
    let log_hi = _mm256_add_pd(hi, lo);
    (log_hi, _mm256_add_pd(_mm256_sub_pd(hi, log_hi), lo))
}

/// [`exp_with_tail`] on four lanes; all ones in the second value where a lane is |x| ≥ 512 or
/// NaN.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn exp_with_tail_x4(
    x: std::arch::x86_64::__m256d,
    tail: std::arch::x86_64::__m256d,
) -> (std::arch::x86_64::__m256d, std::arch::x86_64::__m256d) {
    use std::arch::x86_64::*;
    let magnitude = _mm256_andnot_pd(_mm256_set1_pd(-0.0), x);
    let out = _mm256_cmp_pd::<_CMP_NLT_UQ>(magnitude, _mm256_set1_pd(512.0));
    let two_to_minus_54 = _mm256_set1_pd(f64::from_bits(0x3c90_0000_0000_0000));
    let tiny = _mm256_cmp_pd::<_CMP_LT_OQ>(magnitude, two_to_minus_54);
    let shift = _mm256_set1_pd(SHIFT);
    let z = _mm256_fmadd_pd(x, _mm256_set1_pd(INV_LN2_N), shift);
    let ki = _mm256_castpd_si256(z);
    let kd = _mm256_sub_pd(z, shift);
    let r = _mm256_fmadd_pd(kd, _mm256_set1_pd(NEG_LN2_HI_N), x);
    let r = _mm256_add_pd(_mm256_fmadd_pd(kd, _mm256_set1_pd(NEG_LN2_LO_N), r), tail);
    let entries = lanes_i64(ki).map(|k| TAB[(k & 127) as usize]);
    let scale_tail = from_lanes_u64(entries.map(|e| e[0]));
    let scale_bits = _mm256_castpd_si256(from_lanes_u64(entries.map(|e| e[1])));
    let scale = _mm256_add_epi64(scale_bits, _mm256_slli_epi64::<45>(ki));
    let scale = _mm256_castsi256_pd(scale);
    let r2 = _mm256_mul_pd(r, r);
    let c32 = _mm256_fmadd_pd(r, _mm256_set1_pd(C3), _mm256_set1_pd(C2));
    let low = _mm256_fmadd_pd(r2, c32, _mm256_add_pd(r, scale_tail));
    let c54 = _mm256_fmadd_pd(r, _mm256_set1_pd(C5), _mm256_set1_pd(C4));
    let tmp = _mm256_fmadd_pd(_mm256_mul_pd(r2, r2), c54, low);
    let result = _mm256_fmadd_pd(scale, tmp, scale);
    // |x| < 2⁻⁵⁴: glibc's 1 + x, as in the scalar port.
    (
        _mm256_blendv_pd(result, _mm256_add_pd(_mm256_set1_pd(1.0), x), tiny),
        out,
    )
}

/// The four 64-bit lanes of `v`, lowest first.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn lanes_i64(v: std::arch::x86_64::__m256i) -> [i64; 4] {
    use std::arch::x86_64::*;
    [
        _mm256_extract_epi64::<0>(v),
        _mm256_extract_epi64::<1>(v),
        _mm256_extract_epi64::<2>(v),
        _mm256_extract_epi64::<3>(v),
    ]
}

/// Four bit patterns as the lanes of a vector of doubles, lowest first.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn from_lanes_u64(v: [u64; 4]) -> std::arch::x86_64::__m256d {
    use std::arch::x86_64::*;
    _mm256_castsi256_pd(_mm256_set_epi64x(
        v[3] as i64,
        v[2] as i64,
        v[1] as i64,
        v[0] as i64,
    ))
}

/// Four doubles as the lanes of a vector, lowest first.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn from_lanes_f64(v: [f64; 4]) -> std::arch::x86_64::__m256d {
    use std::arch::x86_64::*;
    _mm256_set_pd(v[3], v[2], v[1], v[0])
}
