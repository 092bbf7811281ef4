//! Q16.16 exp and division for the soft backup, fast on a 32-bit core and equal bit for bit
//! to [`crate::arith::exp_q16`] and [`crate::arith::div_q16`] on the arguments the planner
//! passes (exhaustive and property tests below).

use crate::arith::{div_q16, exp_q16};

/// Entries of [`EXP_HI`]: e^(-a/64) for a = 0..=768 covers [-12, 0].
const HI_LEN: usize = 769;
/// Entries of [`EXP_LO`]: e^(-b/65536) for b = 0..1024.
const LO_LEN: usize = 1024;

/// `base^i` for i = 0..N in Q64 (u128), by repeated multiplication truncated to Q64: the
/// error after i steps is below (i + 1) * 2^-64, far under the Q31 rounding of the tables.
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

/// round(e^(-a/64) * 2^31), a = 0..=768 (3 KiB, flash).
static EXP_HI: [u32; HI_LEN] = to_q31(powers_q64::<HI_LEN>(exp_neg_q64(1 << 58)));
/// round(e^(-b/65536) * 2^31), b = 0..1024 (4 KiB, flash).
static EXP_LO: [u32; LO_LEN] = to_q31(powers_q64::<LO_LEN>(exp_neg_q64(1 << 48)));

/// The rare near-tie case of [`exp_q16_nonpos`], kept out of the hot loop.
#[cold]
#[inline(never)]
fn exp_slow(x: i32) -> i32 {
    exp_q16(x).0
}

/// The rare wide case of [`div_q16_nonpos`], kept out of the hot loop.
#[cold]
#[inline(never)]
fn div_slow(a: i32, b: i32) -> i32 {
    div_q16(a, b).0
}

/// `exp_q16(x).0` for `x <= 0` (never saturates there); 0 for `x > 0` (not its domain).
///
/// `e^(x/65536) = EXP_HI[u >> 10] * EXP_LO[u & 1023]` with `u = -x`: the exact Q62 product of
/// the two Q31 entries differs from the true value by at most 2^31 + 1 (each entry is within
/// half a unit), so rounding it at bit 46 gives the correctly rounded result, which is what
/// `exp_q16` returns for every x <= 0, except where the product lies within 2^32 of a
/// rounding tie: those few arguments take `exp_q16` itself. Below -12 (index past the
/// table) the result is 0, as in `exp_q16`.
#[inline(always)]
pub(crate) fn exp_q16_nonpos(x: i32) -> i32 {
    let u = (x as u32).wrapping_neg(); // -x for x <= 0
    let (Some(&hi), Some(&lo)) = (
        EXP_HI.get((u >> 10) as usize),
        EXP_LO.get((u & 1023) as usize),
    ) else {
        return 0;
    };
    // Q30 top word; rounding adds 2^13, the extra 1 makes both tie neighbours 0x1fff and
    // 0x2000 land on bits 13..1 == 0 (and leaves the result of every other case unchanged).
    let t = (((u64::from(hi) * u64::from(lo)) >> 32) as u32) + 0x2001;
    if (t >> 1) & 0x1fff == 0 {
        return exp_slow(x);
    }
    (t >> 14) as i32
}

/// `div_q16(a, b).0` for `a <= 0` and `b >= 1`, with 32-bit divisions when
/// `-a < 2^21` and `b <= 9 * 2^16` (the soft backup: `a = sum e*d <= 0`, `b = sum e`,
/// at most 9 terms of at most 1.0); other arguments take `div_q16` itself.
///
/// For a <= 0, `floor((a * 2^17 + b) / 2b) = -floor((u * 2^17 + b - 1) / 2b)` with
/// `u = -a`, computed as two long-division steps of 11 and 6 bits (every intermediate
/// below 2^32 since 2b < 2^21).
#[inline(always)]
pub(crate) fn div_q16_nonpos(a: i32, b: i32) -> i32 {
    let u = a.unsigned_abs();
    if a > 0 || u >= 1 << 21 || !(1..=9 << 16).contains(&b) {
        return div_slow(a, b);
    }
    let b = b as u32;
    let d = b << 1;
    let t = u << 11;
    let q2 = t.checked_div(d).unwrap_or(0);
    let t2 = ((t - q2 * d) << 6) + (b - 1);
    let q3 = t2.checked_div(d).unwrap_or(0);
    -(((q2 << 6) + q3) as i32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arith::EXP_Q16_MIN_ARG;
    use proptest::prelude::*;

    #[test]
    fn exp_table_equals_exp_q16_on_every_nonpositive_input() {
        let mut slow = 0;
        for x in (EXP_Q16_MIN_ARG - 4096)..=0 {
            assert_eq!(exp_q16_nonpos(x), exp_q16(x).0, "x = {x}");
            let u = x.unsigned_abs();
            let top = ((u64::from(EXP_HI.get((u >> 10) as usize).copied().unwrap_or(0))
                * u64::from(EXP_LO[(u & 1023) as usize]))
                >> 32) as u32;
            slow += usize::from(((top + 0x2001) >> 1) & 0x1fff == 0);
        }
        assert_eq!(exp_q16_nonpos(i32::MIN), 0);
        // The tie escape is rare (it costs a full exp_q16).
        assert!(slow < 200, "{slow} arguments take the slow path");
    }

    #[test]
    fn tables_are_rounded_exps() {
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
    fn div_edges() {
        for &(a, b) in &[
            (0, 65536),
            (-1, 65536),
            (-(1 << 21) + 1, 65536),
            (-(1 << 21) + 1, 9 << 16),
            (-(1 << 21), 65536),
            (-1, 9 << 16),
            (i32::MIN, 65536),
            (-5, 1),
            (-5, (9 << 16) + 1),
            (7, 65536),
        ] {
            assert_eq!(div_q16_nonpos(a, b), div_q16(a, b).0, "{a} / {b}");
        }
    }

    proptest! {
        #[test]
        fn div_equals_div_q16(a in -(1i32 << 22)..=0, b in 1i32..=(10 << 16)) {
            prop_assert_eq!(div_q16_nonpos(a, b), div_q16(a, b).0);
        }
    }
}
