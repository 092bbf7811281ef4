//! Q16.16 division for the soft backup, fast on a 32-bit core (no 64-bit divide) and equal
//! bit for bit to [`crate::arith::div_q16`] (edge and property tests below).

use crate::arith::div_q16;

/// The rare wide case of [`div_q16_nonpos`], kept out of the hot loop.
#[cold]
#[inline(never)]
fn div_slow(a: i32, b: i32) -> i32 {
    div_q16(a, b).0
}

/// `div_q16(a, b).0` for `a <= 0` and `b >= 1`, with 32-bit divisions when
/// `-a < 2^21` and `1.0 <= b <= 9.0` (the soft backup: `a = sum e*d <= 0`, `b = sum e`,
/// at most 9 terms of at most 1.0, the max's term exactly 1.0); other arguments take
/// `div_q16` itself. With `b >= 1.0` the quotient is below 2^21, so it never saturates.
///
/// For a <= 0, `floor((a * 2^17 + b) / 2b) = -floor((u * 2^17 + b - 1) / 2b)` with
/// `u = -a`, computed as two long-division steps of 11 and 6 bits (every intermediate
/// below 2^32 since 2b < 2^21).
#[inline(always)]
pub(crate) fn div_q16_nonpos(a: i32, b: i32) -> i32 {
    let u = a.unsigned_abs();
    if a > 0 || u >= 1 << 21 || !(1 << 16..=9 << 16).contains(&b) {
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
    use proptest::prelude::*;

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
            (-131_073, 1),
            (-(1 << 21) + 1, 65535),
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
