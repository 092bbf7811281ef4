//! The backends' exp (arithmetic contract v2, crate docs "exp"): table-driven, so that the
//! soft backup costs a few integer operations per action on a 32-bit core.
//!
//! The tables are computed at compile time in integer arithmetic (Q64 powers, truncated,
//! then rounded once), so they are the same on every target; the tests check every entry
//! against f64.

/// Below this Q16.16 argument (-12.0) [`exp_q16`] returns 0: e^-12 * 65536 = 0.40 < 0.5 LSB.
pub const EXP_Q16_MIN_ARG: i32 = -12 * super::Q16_ONE;

/// round(ln 2 * 2^64).
const LN2_Q64: u128 = 12_786_308_645_202_655_660;

/// `base^i` for i = 0..N in Q64 (u128), by repeated multiplication truncated to Q64: the
/// error after i steps is below (i + 1) * 2^-64, far under the rounding of the tables.
const fn powers_q64<const N: usize>(base: u128) -> [u128; N] {
    let mut out = [0u128; N];
    let mut x: u128 = 1 << 64;
    let mut i = 0;
    while i < N {
        out[i] = x;
        x = (x * base) >> 64;
        i += 1;
    }
    out
}

/// e^(-t) in Q64 for 0 <= t <= 1/64 given as Q64 (Taylor series to 2^-64).
const fn exp_neg_q64(t: u128) -> u128 {
    let mut pos: u128 = 1 << 64;
    let mut neg: u128 = 0;
    let mut term: u128 = 1 << 64;
    let mut n = 1u128;
    while n < 16 {
        term = ((term * t) >> 64) / n;
        if n % 2 == 1 {
            neg += term;
        } else {
            pos += term;
        }
        n += 1;
    }
    pos - neg
}

/// Rounds Q64 values below 1 + 2^-33 to Q31 u32 words.
const fn to_q31<const N: usize>(x: [u128; N]) -> [u32; N] {
    let mut out = [0u32; N];
    let mut i = 0;
    while i < N {
        out[i] = ((x[i] + (1 << 32)) >> 33) as u32;
        i += 1;
    }
    out
}

/// `M[k] = round(2^(k/512) * 2^23) - 2^23`, k = 0..=512: the f32 mantissa field of 2^(k/512)
/// (`M[512] = 2^23`), from `2^(k/512) = 2 * r^(512-k)` with `r = e^(-ln 2 / 512)`.
const fn exp2_mantissas() -> [u32; 513] {
    let p = powers_q64::<513>(exp_neg_q64(LN2_Q64 >> 9));
    let mut out = [0u32; 513];
    let mut k = 0;
    while k <= 512 {
        out[k] = (((p[512 - k] + (1 << 39)) >> 40) - (1 << 23)) as u32;
        k += 1;
    }
    out
}

/// round(e^(-a/64) * 2^31), a = 0..=768.
const EXP_HI: [u32; 769] = to_q31(powers_q64::<769>(exp_neg_q64(1 << 58)));
/// round(e^(-b/65536) * 2^31), b = 0..1024.
const EXP_LO: [u32; 1024] = to_q31(powers_q64::<1024>(exp_neg_q64(1 << 48)));
/// Where [`EXP_LO`] starts in [`EXP_Q16_TABLE`].
const LO_AT: usize = 769;
/// [`EXP_HI`] then [`EXP_LO`] in one array (7 KiB, flash), so one base address serves both
/// lookups.
static EXP_Q16_TABLE: [u32; LO_AT + 1024] = concat(&EXP_HI, &EXP_LO);

const fn concat(hi: &[u32; LO_AT], lo: &[u32; 1024]) -> [u32; LO_AT + 1024] {
    let mut out = [0u32; LO_AT + 1024];
    let mut i = 0;
    while i < LO_AT + 1024 {
        out[i] = if i < LO_AT { hi[i] } else { lo[i - LO_AT] };
        i += 1;
    }
    out
}
/// [`exp2_mantissas`] (compile time only: the kernels use the folded tables below).
const EXP2_MANT: [u32; 513] = exp2_mantissas();

/// The f32 exp's knots folded for a 32-bit core (same results as the contract's formula).
/// With `t = n * 2^23 + hi * 2^14 + lo` and `b` bit 13 of `t` (the top bit of `lo`), the
/// result bits `((n + 127) << 23) + M[hi] + ((S * lo) >> 14)`, `S = M[hi + 1] - M[hi]`, equal
/// `t + BASE[h] + smmul(SLOPE[h], t << 18)` for `h = (t >> 13) & 1023 = 2 hi + b`, where
/// `smmul(a, x) = (a * x) >> 32` (signed, 64-bit product), `SLOPE[h] = S - 2^14` and
/// `BASE[h] = M[hi] - hi * 2^14 + 127 * 2^23 + b * SLOPE[h]`. Why: `t << 18` as i32 is
/// `lo * 2^18 - b * 2^32`, so the high word of the product is
/// `((SLOPE * lo) >> 14) - b * SLOPE`, and `t` itself adds `lo`; one multiply-high replaces
/// the mask, multiply and shift of `lo` (one instruction fewer per exp on the M4F). 2 x 4 KiB
/// of flash, as two arrays so that both loads take the index register.
static EXP2_BASE: [i32; 1024] = folded(&EXP2_MANT).0;
/// See [`EXP2_BASE`].
static EXP2_SLOPE: [i32; 1024] = folded(&EXP2_MANT).1;

const fn folded(m: &[u32; 513]) -> ([i32; 1024], [i32; 1024]) {
    let mut base = [0i32; 1024];
    let mut slope = [0i32; 1024];
    let mut h = 0;
    while h < 1024 {
        let k = h / 2;
        let s = (m[k + 1] - m[k]) as i32 - (1 << 14);
        slope[h] = s;
        base[h] = m[k] as i32 - ((k as i32) << 14) + (127 << 23) + (h as i32 % 2) * s;
        h += 1;
    }
    (base, slope)
}

/// f32 `log2(e) * 2^23`, rounded to nearest: 12102203 (exact in f32).
pub const EXP_F32_SCALE: f32 = 12_102_203.0;

/// e^x in f32 (contract v2): `2^(t / 2^23)` with `t = trunc(x * 12102203)`, the fraction of
/// the power of two interpolated linearly between 512 knots.
///
/// 1. `x` NaN: return `x`. `y = x * EXP_F32_SCALE` (one f32 op). `y >= 2^30`: `+inf`.
///    `y < -126 * 2^23`: `0.0`.
/// 2. `t = y` truncated toward zero (exact, |y| < 2^30); `n = t >> 23` (floor),
///    `j = t & (2^23 - 1)`, `hi = j >> 14`, `lo = j & (2^14 - 1)`.
/// 3. `mant = M[hi] + (((M[hi + 1] - M[hi]) * lo) >> 14)` with
///    `M[k] = round(2^(k/512) * 2^23) - 2^23` (integers; `mant < 2^23`).
/// 4. Result: the f32 with bits `((n + 127) << 23) | mant` (always normal).
///
/// `exp_f32(0.0) == exp_f32(-0.0) == 1.0` exactly; monotone. Relative error against f64
/// `exp`: at most 3.3e-7 + |x| * 7.5e-8 (test `exp_f32_error_bound`).
#[inline(always)]
pub fn exp_f32(x: f32) -> f32 {
    if x.is_nan() {
        return x;
    }
    let y = x * EXP_F32_SCALE;
    // Saturating conversion; exact where it matters: |y| >= 2^23 is an integer, so the
    // range tests on t equal those on y.
    let t = y as i32;
    if t.wrapping_add(126 << 23) as u32 >= 254 << 23 {
        return if t < 0 { 0.0 } else { f32::INFINITY };
    }
    f32::from_bits(exp2_of_t(t) as u32)
}

/// Steps 2-4 for `t` in the normal range, with the folded knots ([`EXP2_BASE`]; wrapping,
/// so no panic, outside it: below the range the bits are those of step 4 with a
/// non-positive exponent field, under 2^23).
#[inline(always)]
fn exp2_of_t(t: i32) -> i32 {
    let h = ((t >> 13) & 1023) as usize;
    let (Some(&base), Some(&slope)) = (EXP2_BASE.get(h), EXP2_SLOPE.get(h)) else {
        return 0; // unreachable: h <= 1023
    };
    let high = ((i64::from(slope) * i64::from(t << 18)) >> 32) as i32;
    t.wrapping_add(base).wrapping_add(high)
}

/// The soft backup's exp in f32 (contract v4), on an argument `y` that is already scaled:
/// `y = x * 12102203` in real terms (the plan runs the f32 soft backup on values scaled by
/// `beta * 12102203`, crate docs "Value iteration", so `y` is its `d` itself). It is
/// [`exp_f32`]'s steps 2-4 on `t = trunc(y)` (saturating; NaN gives t = 0), without its
/// range tests, as wrapping i32 arithmetic (`bits = ((n + 127) << 23) + mant` mod 2^32),
/// then **+0 where `bits` is negative** as i32 (`bits & !(bits >> 31)`). So, with
/// `x = y / 12102203`:
/// - `-126 * 2^23 <= t < 2^30` (x from about -87.34 to 88.72): exactly `exp_f32(x)` wherever
///   `y` is `x * 12102203` in f32 (test `exp_f32_scaled_is_exp_f32`);
/// - `t < -127 * 2^23` (x below about -88.03): +0, as [`exp_f32`];
/// - `-127 * 2^23 <= t < -126 * 2^23`, where [`exp_f32`] is +0: the subnormal with bits
///   `mant` (below 2^-126, so it cannot change a sum that holds the arg-max's e, about 1);
/// - `2^30 <= t < 2^30 + 2^23`: the bits of +inf or a NaN; larger t: +0;
/// - NaN: 1.0 (a NaN argument comes from a NaN `d`, so `e * d` and the value are NaN
///   either way and the plan fails with the same error).
///
/// Why scaled: the soft backup's `t` is then one truncation of its `d`, not a product
/// per action (M4F: soft f32 205.9 -> 197 instructions per cell-iteration, contract v4).
/// Its `d` is at most a few roundings above 0, far below 88 * 12102203.
/// The underflow needs no branch: the folded bits are negative for every `t < -127 * 2^23`
/// (they stay above -2^31 + 2^23 for every t), and one BIC with the sign-shifted bits
/// clears them (M4F: one instruction where exp_f32's exact cut at -126 * 2^23 took SUBS,
/// IT, MOVMI: soft f32 226.9 -> 205.9 instructions per cell-iteration, contract v3). The
/// table work is always done, so where most terms underflow, as next to grid-world walls, a
/// branch would skip more (measured with the three-instruction mask: soft f32 terrain 248 ->
/// 237 per cell-iteration, grid world 234 -> 245).
#[inline(always)]
pub fn exp_f32_scaled(y: f32) -> f32 {
    exp2_soft_of_t(y as i32)
}

/// [`exp_f32_scaled`] after its `t = trunc(y)`: the folded bits, negative ones
/// cleared to +0.
#[inline(always)]
fn exp2_soft_of_t(t: i32) -> f32 {
    let bits = exp2_of_t(t);
    f32::from_bits((bits & !(bits >> 31)) as u32)
}
/// e^x in Q16.16 bits (contract v2), `(e, saturated)`.
///
/// - `x > 0`: `(1.0, true)`, clamped (the planner never passes x > 0: beta > 0, d <= 0).
/// - otherwise [`exp_q16_nonpos`].
#[inline]
pub fn exp_q16(x: i32) -> (i32, bool) {
    if x > 0 {
        return (super::Q16_ONE, true);
    }
    (exp_q16_nonpos(x), false)
}

/// e^x in Q16.16 bits for `x <= 0` (contract v2). With `u = -x`:
/// 1. `u > 12 * 2^16` (x < -12): 0.
/// 2. `p = HI[u >> 10] * LO[u & 1023]` (exact u64), `HI[a] = round(e^(-a/64) * 2^31)`,
///    `LO[b] = round(e^(-b/65536) * 2^31)`.
/// 3. Result `((p >> 32) + 2^13) >> 14` (= p / 2^46 rounded to nearest, ties up).
///
/// `exp_q16_nonpos(0) == 65536`. Within 0.5 + 2^-13 LSB of the exact value (exhaustive test
/// `exp_q16_error_bound`). For `x > 0` it returns 0 (not its domain; see [`exp_q16`]).
#[inline(always)]
pub fn exp_q16_nonpos(x: i32) -> i32 {
    exp_q16_of_neg(x.wrapping_neg() as u32)
}

/// `exp_q16_nonpos(-u)`: e^(-u / 65536) in Q16.16 bits, for the kernels that track -x.
#[inline(always)]
pub(crate) fn exp_q16_of_neg(u: u32) -> i32 {
    if u > 12 << 16 {
        return 0;
    }
    let (Some(&hi), Some(&lo)) = (
        EXP_Q16_TABLE.get((u >> 10) as usize),
        EXP_Q16_TABLE.get(LO_AT + (u & 1023) as usize),
    ) else {
        return 0; // unreachable: u >> 10 <= 768
    };
    let top = ((u64::from(hi) * u64::from(lo)) >> 32) as u32;
    ((top + (1 << 13)) >> 14) as i32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn q16_tables_are_rounded_exps() {
        for (a, &e) in EXP_HI.iter().enumerate() {
            let want = (-(a as f64) / 64.0).exp() * 2f64.powi(31);
            assert!((f64::from(e) - want).abs() <= 0.5 + 1e-6, "hi {a}");
        }
        for (b, &e) in EXP_LO.iter().enumerate() {
            let want = (-(b as f64) / 65536.0).exp() * 2f64.powi(31);
            assert!((f64::from(e) - want).abs() <= 0.5 + 1e-6, "lo {b}");
        }
    }

    #[test]
    fn f32_mantissa_table_is_rounded_exp2() {
        for (k, &m) in EXP2_MANT.iter().enumerate() {
            let want = (k as f64 / 512.0).exp2() * 2f64.powi(23) - 2f64.powi(23);
            assert!(
                (f64::from(m) - want).abs() <= 0.5 + 1e-6,
                "k {k}: {m} vs {want}"
            );
        }
        assert_eq!(EXP2_MANT[0], 0);
        // The folded tables give the contract's formula on every knot, on both halves of
        // every segment (bit 13 of t) and at the segment ends, for exponents around 0 and at
        // the bottom of the normal range.
        for n in [-126i32, -1, 0] {
            for hi in 0..512u32 {
                for lo in [0u32, 1, 8191, 8192, 8193, 16383] {
                    let t = (n << 23) | (hi << 14 | lo) as i32;
                    let (m0, m1) = (EXP2_MANT[hi as usize], EXP2_MANT[hi as usize + 1]);
                    let mant = m0 + (((m1 - m0) * lo) >> 14);
                    let want = (((n + 127) as u32) << 23) + mant;
                    assert_eq!(exp2_of_t(t) as u32, want, "n {n} hi {hi} lo {lo}");
                }
            }
        }
        assert_eq!(EXP2_MANT[512], 1 << 23);
    }

    /// The soft backup's exp of the scaled argument `x * 12102203` equals [`exp_f32`] of
    /// `x` below `x * 12102203 = 2^30` but on the
    /// one exponent band below exp_f32's underflow, where it is subnormal: a sweep of bit
    /// patterns from -0.0 to -inf and from +0 up to the edge, every pattern near the
    /// underflow edge, and specials; NaN gives 1.0; above the edge, inf or NaN bits for one
    /// exponent step, then +0.
    #[test]
    fn exp_f32_scaled_is_exp_f32() {
        let soft_of_x = |x: f32| exp_f32_scaled(x * EXP_F32_SCALE);
        let edge = -126.0 * 8_388_608.0 / EXP_F32_SCALE;
        let specials = [
            0.0,
            -0.0,
            -1e-30,
            edge,
            -87.3,
            -87.4,
            -1e30,
            f32::MIN,
            -f32::INFINITY,
        ];
        let sweep = (0..(1u32 << 31)).step_by(4099).map(|b| -f32::from_bits(b));
        let near = (-50_000i32..50_000).map(|i| f32::from_bits((edge.to_bits() as i32 + i) as u32));
        let top = (1u32 << 30) as f32 / EXP_F32_SCALE;
        let positive = (0..top.to_bits()).step_by(4099).map(f32::from_bits);
        let below_top = (1..50_000u32).map(|i| f32::from_bits(top.to_bits() - i));
        let all = specials.into_iter().chain(sweep).chain(near);
        let band = -127 * (1 << 23)..-126 * (1 << 23);
        for x in all.chain(positive).chain(below_top) {
            let t = (x * EXP_F32_SCALE) as i32;
            if x.is_nan() || t >= 1 << 30 {
                continue;
            }
            if band.contains(&t) {
                // exp_f32 is +0 there; the soft exp is the subnormal `mant`.
                assert_eq!(exp_f32(x).to_bits(), 0, "x = {x:e}");
                assert_eq!(soft_of_x(x).to_bits(), exp2_of_t(t) as u32, "x = {x:e}");
                assert!(soft_of_x(x).to_bits() < 1 << 23, "x = {x:e}");
                continue;
            }
            assert_eq!(soft_of_x(x).to_bits(), exp_f32(x).to_bits(), "x = {x:e}");
        }
        // The band's edges: +0 just below it, the subnormal mant inside, exp_f32 above.
        let soft_t = exp2_soft_of_t;
        assert_eq!(soft_t(band.start - 1).to_bits(), 0);
        assert_eq!(soft_t(band.start).to_bits(), 0, "mant of 2^0 is 0");
        assert!(soft_t(band.end - 1).to_bits() < 1 << 23);
        assert_eq!(
            soft_t(band.end).to_bits(),
            1 << 23,
            "2^-126, the smallest normal"
        );
        assert_eq!(soft_of_x(f32::NAN), 1.0);
        // One exponent step past the edge: exponent field 255 (inf at the edge itself).
        assert!(!soft_of_x(top * 1.000_001).is_finite());
        for x in [100.0, 1e10, f32::MAX, f32::INFINITY] {
            assert_eq!(soft_of_x(x).to_bits(), 0, "x = {x:e}");
        }
    }

    #[test]
    fn exp_edges() {
        assert_eq!(exp_q16_nonpos(0), 65536);
        assert_eq!(exp_q16_nonpos(i32::MIN), 0);
        assert_eq!(exp_q16_nonpos(EXP_Q16_MIN_ARG - 1), 0);
        assert_eq!(exp_f32(-1e-30), 1.0);
        assert!(exp_f32(-87.0) > 0.0 && exp_f32(-87.5) == 0.0);
        assert!(exp_f32(88.7) < f32::INFINITY && exp_f32(88.73) == f32::INFINITY);
    }
}
