//! The trainer's exp: fast, branch-free, the same bits on every target.

/// exp(x) for training, accurate to about 2e-7 relative for x in [-87, 88];
/// exactly 0 below -87 (this is what masks off-grid actions); clamped at 88.
///
/// Cody-Waite range reduction `x = n ln2 + r`, |r| <= ln2/2, then
/// `1 + r + r^2 P(r)` with a fitted cubic P and an exponent built
/// from the bits of n. Branch-free, so loops over it vectorize; the fused
/// multiply-adds are `mul_add`, correctly rounded on every target (one
/// instruction where the CPU has FMA), so every build gives the same bits.
/// Used by the trainer only; the deployed backends use svin-core's exp.
#[inline(always)]
pub fn fast_exp(x: f32) -> f32 {
    let y = exp_reduced(x.clamp(-87.0, 88.0));
    if x < -87.0 {
        0.0
    } else {
        y
    }
}

/// [`fast_exp`] for `x <= 0` (softmax weights `exp(beta (Q_a - max Q))`),
/// exactly 0 below `cut` (>= -87): one clamp instead of two, and the cut
/// shares the select that masks off-grid actions.
#[inline(always)]
pub(super) fn exp_nonpos(x: f32, cut: f32) -> f32 {
    let y = exp_reduced(x.max(-87.0));
    if x < cut {
        0.0
    } else {
        y
    }
}

/// The body of [`fast_exp`] for `xc` in [-87, 88].
#[inline(always)]
fn exp_reduced(xc: f32) -> f32 {
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    // 1.5 * 2^23: adding it rounds to an integer.
    const MAGIC: f32 = 12_582_912.0;
    // P(r) ~ (exp(r) - 1 - r) / r^2, fitted for least maximum relative error
    // of exp on |r| <= ln2/2 (1.05e-7 in exact arithmetic; the f32 total is
    // checked by `fast_exp_accuracy`).
    const P: [f32; 4] = [8.312_525e-3, 4.189_011_5e-2, 1.666_711_4e-1, 4.999_923e-1];
    let t = xc.mul_add(LOG2E, MAGIC);
    let n = t - MAGIC;
    let ni = (t.to_bits() as i32).wrapping_sub(MAGIC.to_bits() as i32);
    let r = (-n).mul_add(LN2_HI, xc);
    let r = (-n).mul_add(LN2_LO, r);
    let mut poly = P[0];
    for &c in &P[1..] {
        poly = poly.mul_add(r, c);
    }
    let p = poly.mul_add(r * r, r) + 1.0;
    // 2^n as the bits of a float; n in [-126, 127] after the clamp.
    let scale = f32::from_bits(((ni + 127) as u32) << 23);
    p * scale
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vi::NEG;

    #[test]
    fn fast_exp_accuracy() {
        let mut worst = 0.0f64;
        let mut x = -87.0f32;
        while x <= 88.0 {
            let y = fast_exp(x) as f64;
            let e = (x as f64).exp();
            worst = worst.max(((y - e) / e).abs());
            x += 0.000_37;
        }
        eprintln!("fast_exp worst relative error {worst:e}");
        assert!(worst < 3e-7, "worst relative error {worst}");
        assert_eq!(fast_exp(-87.5), 0.0);
        assert_eq!(fast_exp(NEG), 0.0);
        assert_eq!(fast_exp(0.0), 1.0);
        let mut x = -100.0f32;
        while x <= 0.0 {
            let want = if x < -40.0 { 0.0 } else { fast_exp(x) };
            assert_eq!(exp_nonpos(x, -40.0).to_bits(), want.to_bits(), "x = {x}");
            assert_eq!(
                exp_nonpos(x, -87.0).to_bits(),
                fast_exp(x).to_bits(),
                "x = {x}"
            );
            x += 0.0071;
        }
    }
}
