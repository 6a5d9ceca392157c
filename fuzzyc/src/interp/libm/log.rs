//! glibc's `log` (2.28 and later: the ARM optimized-routines algorithm, also musl's), operation
//! for operation as glibc's FMA build `__ieee754_log_fma` computes it (glibc's ifunc picks that
//! build on every x86-64 with FMA; the contractions below are read off its disassembly in
//! glibc 2.36). `f64::mul_add` is one exactly rounded multiply-add whatever the target, so this
//! gives that build's results everywhere; it is fast where it is inlined into code compiled
//! with FMA (see [`super`]).
//!
//! glibc has two paths, both ported. For x in [1 − 2⁻⁴, 1 + 0x1.09p−4), where |log x| < 0.065
//! needs more accuracy than the table gives, a polynomial of degree 12 in r = x − 1 with its
//! r² term in double-double; for every other positive normal finite x, x = 2ᵏ·z and a
//! 128-entry table of log c for c close to z, leaving a degree-6 polynomial in z/c − 1.
//! Everything else calls libm, where glibc takes its special-case path: x ≤ 0 (±0 too),
//! subnormal, infinite or NaN (glibc scales a subnormal into the table path; rare enough to
//! leave to it).
//!
//! The constants are `__log_data` read from glibc 2.36 with gdb (`x/274gx &__log_data`), the
//! same values as optimized-routines' `log_data.c`; the FMA build does not read the table's
//! `tab2` (the non-FMA build's c as chi + clo). Checked bit for bit against this glibc's `log`
//! on 2·10⁹ random inputs (uniform in (0, 10] and (0, 1), 1 ± 10⁻³…10⁻¹⁵, both sides of the
//! near-1 window's edges, log-uniform over [10⁻³⁰⁰, 10³⁰⁰], a Sigmoid term's inverse arguments
//! 1/μ − 1 and μ/(1 − μ), raw bits, 1 and the special cases) and 5·10⁷ consecutive doubles
//! around every edge of the two paths and of the table's subintervals. Split into a multiply
//! and an add one at a time (on 6·10⁸ more inputs), the contractions z·invc − 1, r²·A0 + lo
//! and r³·poly + … of the table path and r·B2 + B1, r²·B3 + …, r³·(…) + … and q·r³ + lo of the
//! near-1 path each change some results; the others, several of them exact products where
//! fusing cannot matter, rest on the disassembly alone.

/// `__log_data.tab`, as bits of {invc, logc}: entry i covers the z in [OFF, 2·OFF) whose top
/// 7 mantissa bits (after subtracting [`OFF`]) are i; invc = 1/c for a c near the middle of
/// the subinterval, chosen so that log c is within 2⁻⁶⁶ of logc, a double with 11 trailing
/// zeros (k·[`LN2_HI`] + logc is then exact).
const LOG_TAB: [[u64; 2]; 128] = [
    [0x3ff734f0c3e0de9f, 0xbfd7cc7f79e69000],
    [0x3ff713786a2ce91f, 0xbfd76feec20d0000],
    [0x3ff6f26008fab5a0, 0xbfd713e31351e000],
    [0x3ff6d1a61f138c7d, 0xbfd6b85b38287800],
    [0x3ff6b1490bc5b4d1, 0xbfd65d5590807800],
    [0x3ff69147332f0cba, 0xbfd602d076180000],
    [0x3ff6719f18224223, 0xbfd5a8ca86909000],
    [0x3ff6524f99a51ed9, 0xbfd54f4356035000],
    [0x3ff63356aa8f24c4, 0xbfd4f637c36b4000],
    [0x3ff614b36b9ddc14, 0xbfd49da7fda85000],
    [0x3ff5f66452c65c4c, 0xbfd445923989a800],
    [0x3ff5d867b5912c4f, 0xbfd3edf439b0b800],
    [0x3ff5babccb5b90de, 0xbfd396ce448f7000],
    [0x3ff59d61f2d91a78, 0xbfd3401e17bda000],
    [0x3ff5805612465687, 0xbfd2e9e2ef468000],
    [0x3ff56397cee76bd3, 0xbfd2941b3830e000],
    [0x3ff54725e2a77f93, 0xbfd23ec58cda8800],
    [0x3ff52aff42064583, 0xbfd1e9e129279000],
    [0x3ff50f22dbb2bddf, 0xbfd1956d2b48f800],
    [0x3ff4f38f4734ded7, 0xbfd141679ab9f800],
    [0x3ff4d843cfde2840, 0xbfd0edd094ef9800],
    [0x3ff4bd3ec078a3c8, 0xbfd09aa518db1000],
    [0x3ff4a27fc3e0258a, 0xbfd047e65263b800],
    [0x3ff4880524d48434, 0xbfcfeb224586f000],
    [0x3ff46dce1b192d0b, 0xbfcf474a7517b000],
    [0x3ff453d9d3391854, 0xbfcea4443d103000],
    [0x3ff43a2744b4845a, 0xbfce020d44e9b000],
    [0x3ff420b54115f8fb, 0xbfcd60a22977f000],
    [0x3ff40782da3ef4b1, 0xbfccc00104959000],
    [0x3ff3ee8f5d57fe8f, 0xbfcc202956891000],
    [0x3ff3d5d9a00b4ce9, 0xbfcb81178d811000],
    [0x3ff3bd60c010c12b, 0xbfcae2c9ccd3d000],
    [0x3ff3a5242b75dab8, 0xbfca45402e129000],
    [0x3ff38d22cd9fd002, 0xbfc9a877681df000],
    [0x3ff3755bc5847a1c, 0xbfc90c6d69483000],
    [0x3ff35dce49ad36e2, 0xbfc87120a645c000],
    [0x3ff34679984dd440, 0xbfc7d68fb4143000],
    [0x3ff32f5cceffcb24, 0xbfc73cb83c627000],
    [0x3ff3187775a10d49, 0xbfc6a39a9b376000],
    [0x3ff301c8373e3990, 0xbfc60b3154b7a000],
    [0x3ff2eb4ebb95f841, 0xbfc5737d76243000],
    [0x3ff2d50a0219a9d1, 0xbfc4dc7b8fc23000],
    [0x3ff2bef9a8b7fd2a, 0xbfc4462c51d20000],
    [0x3ff2a91c7a0c1bab, 0xbfc3b08abc830000],
    [0x3ff293726014b530, 0xbfc31b996b490000],
    [0x3ff27dfa5757a1f5, 0xbfc2875490a44000],
    [0x3ff268b39b1d3bbf, 0xbfc1f3b9f879a000],
    [0x3ff2539d838ff5bd, 0xbfc160c8252ca000],
    [0x3ff23eb7aac9083b, 0xbfc0ce7f57f72000],
    [0x3ff22a012ba940b6, 0xbfc03cdc49fea000],
    [0x3ff2157996cc4132, 0xbfbf57bdbc4b8000],
    [0x3ff201201dd2fc9b, 0xbfbe370896404000],
    [0x3ff1ecf4494d480b, 0xbfbd17983ef94000],
    [0x3ff1d8f5528f6569, 0xbfbbf9674ed8a000],
    [0x3ff1c52311577e7c, 0xbfbadc79202f6000],
    [0x3ff1b17c74cb26e9, 0xbfb9c0c3e7288000],
    [0x3ff19e010c2c1ab6, 0xbfb8a646b372c000],
    [0x3ff18ab07bb670bd, 0xbfb78d01b3ac0000],
    [0x3ff1778a25efbcb6, 0xbfb674f145380000],
    [0x3ff1648d354c31da, 0xbfb55e0e6d878000],
    [0x3ff151b990275fdd, 0xbfb4485cdea1e000],
    [0x3ff13f0ea432d24c, 0xbfb333d94d6aa000],
    [0x3ff12c8b7210f9da, 0xbfb22079f8c56000],
    [0x3ff11a3028ecb531, 0xbfb10e4698622000],
    [0x3ff107fbda8434af, 0xbfaffa6c6ad20000],
    [0x3ff0f5ee0f4e6bb3, 0xbfadda8d4a774000],
    [0x3ff0e4065d2a9fce, 0xbfabbcece4850000],
    [0x3ff0d244632ca521, 0xbfa9a1894012c000],
    [0x3ff0c0a77ce2981a, 0xbfa788583302c000],
    [0x3ff0af2f83c636d1, 0xbfa5715e67d68000],
    [0x3ff09ddb98a01339, 0xbfa35c8a49658000],
    [0x3ff08cabaf52e7df, 0xbfa149e364154000],
    [0x3ff07b9f2f4e28fb, 0xbf9e72c082eb8000],
    [0x3ff06ab58c358f19, 0xbf9a55f152528000],
    [0x3ff059eea5ecf92c, 0xbf963d62cf818000],
    [0x3ff04949cdd12c90, 0xbf9228fb8caa0000],
    [0x3ff038c6c6f0ada9, 0xbf8c317b20f90000],
    [0x3ff02865137932a9, 0xbf8419355daa0000],
    [0x3ff0182427ea7348, 0xbf781203c2ec0000],
    [0x3ff008040614b195, 0xbf60040979240000],
    [0x3fefe01ff726fa1a, 0x3f6feff384900000],
    [0x3fefa11cc261ea74, 0x3f87dc41353d0000],
    [0x3fef6310b081992e, 0x3f93cea3c4c28000],
    [0x3fef25f63ceeadcd, 0x3f9b9fc114890000],
    [0x3feee9c8039113e7, 0x3fa1b0d8ce110000],
    [0x3feeae8078cbb1ab, 0x3fa58a5bd001c000],
    [0x3fee741aa29d0c9b, 0x3fa95c8340d88000],
    [0x3fee3a91830a99b5, 0x3fad276aef578000],
    [0x3fee01e009609a56, 0x3fb07598e598c000],
    [0x3fedca01e577bb98, 0x3fb253f5e30d2000],
    [0x3fed92f20b7c9103, 0x3fb42edd8b380000],
    [0x3fed5cac66fb5cce, 0x3fb606598757c000],
    [0x3fed272caa5ede9d, 0x3fb7da76356a0000],
    [0x3fecf26e3e6b2ccd, 0x3fb9ab434e1c6000],
    [0x3fecbe6da2a77902, 0x3fbb78c7bb0d6000],
    [0x3fec8b266d37086d, 0x3fbd431332e72000],
    [0x3fec5894bd5d5804, 0x3fbf0a3171de6000],
    [0x3fec26b533bb9f8c, 0x3fc067152b914000],
    [0x3febf583eeece73f, 0x3fc147858292b000],
    [0x3febc4fd75db96c1, 0x3fc2266ecdca3000],
    [0x3feb951e0c864a28, 0x3fc303d7a6c55000],
    [0x3feb65e2c5ef3e2c, 0x3fc3dfc33c331000],
    [0x3feb374867c9888b, 0x3fc4ba366b7a8000],
    [0x3feb094b211d304a, 0x3fc5933928d1f000],
    [0x3feadbe885f2ef7e, 0x3fc66acd2418f000],
    [0x3feaaf1d31603da2, 0x3fc740f8ec669000],
    [0x3fea82e63fd358a7, 0x3fc815c0f51af000],
    [0x3fea5740ef09738b, 0x3fc8e92954f68000],
    [0x3fea2c2a90ab4b27, 0x3fc9bb3602f84000],
    [0x3fea01a01393f2d1, 0x3fca8bed1c2c0000],
    [0x3fe9d79f24db3c1b, 0x3fcb5b515c01d000],
    [0x3fe9ae2505c7b190, 0x3fcc2967ccbcc000],
    [0x3fe9852ef297ce2f, 0x3fccf635d5486000],
    [0x3fe95cbaeea44b75, 0x3fcdc1bd3446c000],
    [0x3fe934c69de74838, 0x3fce8c01b8cfe000],
    [0x3fe90d4f2f6752e6, 0x3fcf5509c0179000],
    [0x3fe8e6528effd79d, 0x3fd00e6c121fb800],
    [0x3fe8bfce9fcc007c, 0x3fd071b80e93d000],
    [0x3fe899c0dabec30e, 0x3fd0d46b9e867000],
    [0x3fe87427aa2317fb, 0x3fd13687334bd000],
    [0x3fe84f00acb39a08, 0x3fd1980d67234800],
    [0x3fe82a49e8653e55, 0x3fd1f8ffe0cc8000],
    [0x3fe8060195f40260, 0x3fd2595fd7636800],
    [0x3fe7e22563e0a329, 0x3fd2b9300914a800],
    [0x3fe7beb377dcb5ad, 0x3fd3187210436000],
    [0x3fe79baa679725c2, 0x3fd377266dec1800],
    [0x3fe77907f2170657, 0x3fd3d54ffbaf3000],
    [0x3fe756cadbd6130c, 0x3fd432eee32fe000],
];

/// ln 2 split for k·ln 2 in two parts: `__log_data.ln2hi` (its low 11 bits are zero, so
/// `k·LN2_HI` is exact for every exponent k) and `__log_data.ln2lo`.
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fefa_3800);
const LN2_LO: f64 = f64::from_bits(0x3d2e_f357_93c7_6730);

/// `__log_data.poly`: log(1 + r) ≈ r + A0·r² + A1·r³ + A2·r⁴ + A3·r⁵ + A4·r⁶ for the table
/// path's |r| < 1/256.
const A0: f64 = f64::from_bits(0xbfe0_0000_0000_0001);
const A1: f64 = f64::from_bits(0x3fd5_5555_5551_305b);
const A2: f64 = f64::from_bits(0xbfcf_ffff_ffeb_4590);
const A3: f64 = f64::from_bits(0x3fc9_99b3_24f1_0111);
const A4: f64 = f64::from_bits(0xbfc5_5575_e506_c89f);

/// `__log_data.poly1`: log(1 + r) ≈ r + B0·r² + B1·r³ + … + B10·r¹² near x = 1; B0 = −1/2
/// exactly, so that B0·r_hi² is exact.
const B0: f64 = f64::from_bits(0xbfe0_0000_0000_0000);
const B1: f64 = f64::from_bits(0x3fd5_5555_5555_5577);
const B2: f64 = f64::from_bits(0xbfcf_ffff_ffff_fdcb);
const B3: f64 = f64::from_bits(0x3fc9_9999_9995_dd0c);
const B4: f64 = f64::from_bits(0xbfc5_5555_5567_45a7);
const B5: f64 = f64::from_bits(0x3fc2_4924_a344_de30);
const B6: f64 = f64::from_bits(0xbfbf_ffff_a442_3d65);
const B7: f64 = f64::from_bits(0x3fbc_7184_282a_d6ca);
const B8: f64 = f64::from_bits(0xbfb9_99eb_43b0_68ff);
const B9: f64 = f64::from_bits(0x3fb7_8182_f7af_d085);
const B10: f64 = f64::from_bits(0xbfb5_5213_75d1_45cd);

/// The bits of 1 − 2⁻⁴ and 1 + 0x1.09p−4: the near-1 path takes x in [NEAR_ONE_LO,
/// NEAR_ONE_HI), tested as one unsigned comparison of the bits (negative x and NaN fail it).
const NEAR_ONE_LO: u64 = 0x3fee_0000_0000_0000;
const NEAR_ONE_HI: u64 = 0x3ff1_0900_0000_0000;

/// 2²⁷: r·2²⁷ + r − r·2²⁷ rounds r to its top 26 bits, so that its square is exact.
const SPLIT: f64 = f64::from_bits(0x41a0_0000_0000_0000);

/// The bits of 0x1.6p−1 ≈ 0.6875 (glibc's `OFF`): x is split as 2ᵏ·z with z in [OFF, 2·OFF).
const OFF: u64 = 0x3fe6_0000_0000_0000;

/// log x, bit for bit as glibc's FMA build.
#[inline(always)]
pub(crate) fn log(x: f64) -> f64 {
    match log_in_range(x) {
        Some(result) => result,
        None => libm_log(x),
    }
}

/// log x as glibc's two main paths compute it, or `None` where glibc takes its special-case
/// path (x ≤ 0, −0, subnormal, infinite or NaN); visible to the crate so that tests can tell
/// which inputs the port itself computes.
#[inline(always)]
pub(crate) fn log_in_range(x: f64) -> Option<f64> {
    let x_bits = x.to_bits();
    if x_bits.wrapping_sub(NEAR_ONE_LO) < NEAR_ONE_HI - NEAR_ONE_LO {
        return Some(log_near_one(x));
    }
    // glibc's test on the top 16 bits (sign, exponent, 4 mantissa bits): 0x0010..=0x7fef for
    // positive normal finite x.
    let top = (x_bits >> 48) as u32;
    if top.wrapping_sub(0x0010) >= 0x7ff0 - 0x0010 {
        return None;
    }
    Some(log_by_table(x_bits))
}

/// log x for x in [1 − 2⁻⁴, 1 + 0x1.09p−4).
#[inline(always)]
fn log_near_one(x: f64) -> f64 {
    // glibc returns +0 for x = 1 itself (so that it is +0 in every rounding mode; the
    // polynomial gives +0 too when rounding to nearest). In this window only x = 1 equals 1.0,
    // so this is glibc's test of the bits; as a float comparison LLVM keeps the table path as
    // the fall-through, an instruction less per call.
    if x == 1.0 {
        return 0.0;
    }
    let r = x - 1.0;
    let r2 = r * r;
    let r3 = r * r2;
    // B1 + B2·r + … + B10·r⁹ grouped as in the source, (B1 + B2·r + B3·r²) + r³·((B4 + …) +
    // r³·(B7 + B8·r + B9·r² + B10·r³)); GCC fuses every a·b + c.
    let q = r3.mul_add(
        r3.mul_add(
            r3.mul_add(B10, r2.mul_add(B9, r.mul_add(B8, B7))),
            r2.mul_add(B6, r.mul_add(B5, B4)),
        ),
        r2.mul_add(B3, r.mul_add(B2, B1)),
    );
    // r = r_hi + r_lo with r_hi² exact; GCC fuses w = r·2²⁷ into both sides of the source's
    // r + w − w (w is exact, so that changes nothing).
    let r_hi = (-SPLIT).mul_add(r, r.mul_add(SPLIT, r));
    let r_lo = r - r_hi;
    // hi + lo = r + B0·r_hi², with B0·r_hi² (exact) fused into both sums.
    let r_hi2 = r_hi * r_hi;
    let hi = r_hi2.mul_add(B0, r);
    let lo = r_hi2.mul_add(B0, r - hi);
    // Plus B0·r² − B0·r_hi² = B0·r_lo·(r_hi + r).
    let lo = (B0 * r_lo).mul_add(r_hi + r, lo);
    // The source's y = r³·q; y += lo; y += hi, with r³·q fused into the first sum.
    hi + q.mul_add(r3, lo)
}

/// log x for positive normal finite x given as bits, outside the near-1 window.
#[inline(always)]
fn log_by_table(x_bits: u64) -> f64 {
    // x = 2ᵏ·z, z in [OFF, 2·OFF); log x = k·ln 2 + log c + log(z/c).
    let tmp = x_bits.wrapping_sub(OFF);
    let index = ((tmp >> 45) % 128) as usize;
    let k = f64::from((tmp as i64 >> 52) as i32);
    let z = f64::from_bits(x_bits.wrapping_sub(tmp & (0xfff << 52)));
    let [inv_c, log_c] = LOG_TAB[index].map(f64::from_bits);
    // z/c − 1, one rounding (`__builtin_fma` in glibc's source).
    let r = z.mul_add(inv_c, -1.0);
    // hi + lo = k·ln 2 + log c + r; GCC fuses both k·ln 2 products (the first sum is exact:
    // [`LOG_TAB`]).
    let w = k.mul_add(LN2_HI, log_c);
    let hi = w + r;
    let lo = k.mul_add(LN2_LO, w - hi + r);
    // The source's lo + A0·r² + r³·(A1 + A2·r + r²·(A3 + A4·r)) + hi, as GCC contracts it.
    let r2 = r * r;
    let poly = r2.mul_add(r.mul_add(A4, A3), r.mul_add(A2, A1));
    (r * r2).mul_add(poly, r2.mul_add(A0, lo)) + hi
}

/// The special cases, out of line.
#[cold]
#[inline(never)]
fn libm_log(x: f64) -> f64 {
    x.ln()
}
