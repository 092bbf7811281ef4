//! Scalar primitives of the deployed arithmetic contract (crate docs, "Arithmetic contract").
//!
//! These are the only operations the planner performs on numbers. They are public so an
//! independent reference implementation can call them instead of re-deriving them; every
//! function here is total (no panic for any input) and platform independent (no `mul_add`,
//! no native byte order, no float intrinsics).
//!
//! Q16.16 functions work on raw `i32` bits (value = bits / 65536) so they are available without
//! the `fixed` feature; the `fixed` backend wraps them for `fixed::types::I16F16`. Each Q16.16
//! function returns `(result, saturated)`: `saturated` is true when the exact result did not fit
//! and was clamped (the planner counts these).

/// 1.0 in Q16.16 bits.
pub const Q16_ONE: i32 = 1 << 16;

mod exp;
#[cfg(feature = "fixed")]
pub(crate) use exp::exp_q16_of_neg;
pub use exp::{exp_f32, exp_f32_scaled, exp_q16, exp_q16_nonpos, EXP_F32_SCALE, EXP_Q16_MIN_ARG};

/// ReLU as both backends apply it: `x` if `x > 0`, else zero (so `-0.0` and NaN give `+0.0`).
pub fn relu_f32(x: f32) -> f32 {
    if x > 0.0 {
        x
    } else {
        0.0
    }
}

/// The f32 backend's scale and bias application: `(acc * scale) + bias`, two rounded
/// operations (never fused).
pub fn apply_scale_f32(acc: f32, scale: f32, bias: f32) -> f32 {
    acc * scale + bias
}

/// Rounds a finite f32 `t` whose magnitude is below 2^63 to the nearest integer, ties to
/// even. Exact: for |t| >= 2^23 `t` is already an integer.
fn round_ties_even_f32(t: f32) -> i64 {
    let i = t as i64; // truncation toward zero; exact integer part
    let frac = t - i as f32; // exact (both operands within one binade of each other or frac = 0)
    if frac > 0.5 || (frac == 0.5 && i & 1 == 1) {
        i + 1
    } else if frac < -0.5 || (frac == -0.5 && i & 1 == 1) {
        i - 1
    } else {
        i
    }
}

/// f32 -> Q16.16 bits: `round_ties_even(x * 65536)` (the product is exact), clamped to
/// `[i32::MIN, i32::MAX]` with `saturated = true` when clamped. NaN gives `(0, true)` (the
/// planner rejects NaN inputs before converting; this only keeps the function total).
pub fn f32_to_q16(x: f32) -> (i32, bool) {
    if x.is_nan() {
        return (0, true);
    }
    let t = x * 65536.0;
    if t >= 2_147_483_648.0 {
        return (i32::MAX, true);
    }
    if t < -2_147_483_648.0 {
        return (i32::MIN, true);
    }
    let r = round_ties_even_f32(t);
    // r is in [-2^31, 2^31]; 2^31 can appear only from rounding 2^31 - 0.5, which f32 cannot hold.
    match i32::try_from(r) {
        Ok(v) => (v, false),
        Err(_) => (if r > 0 { i32::MAX } else { i32::MIN }, true),
    }
}

/// Q16.16 bits -> f32 (`bits as f32 / 65536`, one rounding in the int->float conversion).
pub fn q16_to_f32(x: i32) -> f32 {
    x as f32 / 65536.0
}

/// A convolution scale as the Q16.16 backend uses it: Q32.32 bits
/// `round_ties_even(scale * 2^32)` (the product is exact), clamped to `[0, i64::MAX]`.
/// `saturated` is true when clamped at the top, or when a positive scale rounded to 0
/// (below 2^-33) and so lost all precision. NaN or negative gives `(0, true)`.
pub fn scale_to_q32(scale: f32) -> (i64, bool) {
    if scale.is_nan() || scale < 0.0 {
        return (0, true);
    }
    let t = scale * 4_294_967_296.0;
    if t >= 9_223_372_036_854_775_808.0 {
        return (i64::MAX, true);
    }
    let r = round_ties_even_f32(t);
    (r, r == 0 && scale > 0.0)
}

/// Clamps an i128 into i32 and reports whether it had to.
fn sat_i32(v: i128) -> (i32, bool) {
    match i32::try_from(v) {
        Ok(x) => (x, false),
        Err(_) => (if v > 0 { i32::MAX } else { i32::MIN }, true),
    }
}

/// Q16.16 scale application: `acc` is the exact integer sum of `int8 weight * Q16.16 input
/// bits`; the result is `(acc * scale_q32 + 2^31) >> 32` (exact i128 product, arithmetic shift:
/// round to nearest, ties toward +inf), saturated to i32.
pub fn apply_scale_q16(acc: i64, scale_q32: i64) -> (i32, bool) {
    let p = i128::from(acc) * i128::from(scale_q32);
    sat_i32((p + (1i128 << 31)) >> 32)
}

/// Saturating Q16.16 addition.
pub fn add_q16(a: i32, b: i32) -> (i32, bool) {
    match a.checked_add(b) {
        Some(v) => (v, false),
        None => (a.saturating_add(b), true),
    }
}

/// Saturating Q16.16 subtraction.
pub fn sub_q16(a: i32, b: i32) -> (i32, bool) {
    match a.checked_sub(b) {
        Some(v) => (v, false),
        None => (a.saturating_sub(b), true),
    }
}

/// Saturating Q16.16 multiplication: `(a * b + 2^15) >> 16` on the exact i64 product
/// (arithmetic shift: round to nearest, ties toward +inf), saturated to i32.
pub fn mul_q16(a: i32, b: i32) -> (i32, bool) {
    // |a * b| <= 2^62, so the rounding add cannot overflow i64.
    let p = i64::from(a) * i64::from(b);
    let r = (p + (1 << 15)) >> 16;
    match i32::try_from(r) {
        Ok(v) => (v, false),
        Err(_) => (if r > 0 { i32::MAX } else { i32::MIN }, true),
    }
}

/// Q16.16 division for a positive divisor: `floor((2 * a * 2^16 + b) / (2 * b))` in i64, i.e.
/// `a / b` rounded to nearest with ties toward +inf, saturated to i32. `b <= 0` (never used by
/// the planner, whose divisor is a sum of exps that is >= 1) gives `(0, true)`.
pub fn div_q16(a: i32, b: i32) -> (i32, bool) {
    if b <= 0 {
        return (0, true);
    }
    let n = (i64::from(a) << 17) + i64::from(b);
    let d = i64::from(b) << 1;
    match n.checked_div_euclid(d) {
        Some(q) => sat_i32(i128::from(q)),
        None => (0, true),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f32_to_q16_rounds_ties_to_even_and_saturates() {
        assert_eq!(f32_to_q16(1.0), (65536, false));
        assert_eq!(f32_to_q16(-1.5), (-98304, false));
        // 0.5 LSB ties: 0.5/65536 -> 0 (even), 1.5/65536 -> 2.
        assert_eq!(f32_to_q16(0.5 / 65536.0), (0, false));
        assert_eq!(f32_to_q16(1.5 / 65536.0), (2, false));
        assert_eq!(f32_to_q16(-1.5 / 65536.0), (-2, false));
        assert_eq!(f32_to_q16(0.7 / 65536.0), (1, false));
        assert_eq!(f32_to_q16(32768.0), (i32::MAX, true));
        assert_eq!(f32_to_q16(-32768.0), (i32::MIN, false));
        assert_eq!(f32_to_q16(-1e30), (i32::MIN, true));
        assert_eq!(f32_to_q16(f32::INFINITY), (i32::MAX, true));
        assert_eq!(f32_to_q16(f32::NAN), (0, true));
    }

    #[test]
    fn mul_div_round_to_nearest() {
        assert_eq!(mul_q16(Q16_ONE, Q16_ONE), (Q16_ONE, false));
        assert_eq!(mul_q16(1, 1 << 15), (1, false)); // 0.5 LSB -> up
        assert_eq!(mul_q16(-1, 1 << 15), (0, false)); // -0.5 LSB -> up (toward +inf)
        assert_eq!(mul_q16(i32::MAX, i32::MAX), (i32::MAX, true));
        assert_eq!(mul_q16(i32::MIN, i32::MAX), (i32::MIN, true));
        assert_eq!(div_q16(Q16_ONE, 3 * Q16_ONE), (21845, false));
        assert_eq!(div_q16(2 * Q16_ONE, 3 * Q16_ONE), (43691, false));
        assert_eq!(div_q16(-Q16_ONE, 3 * Q16_ONE), (-21845, false));
        assert_eq!(div_q16(i32::MAX, 1), (i32::MAX, true));
        assert_eq!(div_q16(5, 0), (0, true));
        assert_eq!(add_q16(i32::MAX, 1), (i32::MAX, true));
        assert_eq!(sub_q16(i32::MIN, 1), (i32::MIN, true));
    }

    #[test]
    fn scale_application() {
        let (s, sat) = scale_to_q32(0.25);
        assert!(!sat);
        assert_eq!(s, 1 << 30);
        assert_eq!(apply_scale_q16(4 * i64::from(Q16_ONE), s), (Q16_ONE, false));
        assert_eq!(apply_scale_q16(i64::MAX, s), (i32::MAX, true));
        assert!(scale_to_q32(1e-12).1);
        assert_eq!(scale_to_q32(f32::MAX), (i64::MAX, true));
    }

    #[test]
    fn exp_exact_points() {
        assert_eq!(exp_f32(0.0), 1.0);
        assert_eq!(exp_f32(-0.0), 1.0);
        assert_eq!(exp_q16(0), (Q16_ONE, false));
        assert_eq!(exp_f32(-100.0), 0.0);
        assert_eq!(exp_f32(100.0), f32::INFINITY);
        assert!(exp_f32(f32::NAN).is_nan());
        assert_eq!(exp_q16(i32::MIN), (0, false));
        assert_eq!(exp_q16(1), (Q16_ONE, true));
        assert_eq!(exp_q16(i32::MAX), (Q16_ONE, true));
    }
}
