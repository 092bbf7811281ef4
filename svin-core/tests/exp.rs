//! The contract's exp functions (crate docs "exp", contract v2) against f64: the error
//! bounds the docs state, the tails, and monotonicity.

use svin_core::arith;

/// Relative error of exp_f32 over a dense sweep of [-87, 88.7] plus every 997th f32 bit
/// pattern in range: at most 3.3e-7 + |x| * 7.5e-8 (the |x| term is the rounding of
/// x * log2(e) * 2^23); monotone along the sweep.
#[test]
fn exp_f32_error_bound() {
    let mut worst = 0.0f64;
    let mut worst_small = 0.0f64;
    let mut check = |x: f32| {
        let got = arith::exp_f32(x) as f64;
        let want = (x as f64).exp();
        let rel = ((got - want) / want).abs();
        let allowed = 3.3e-7 + f64::from(x.abs()) * 7.5e-8;
        assert!(
            rel <= allowed,
            "x = {x}: relative error {rel:.3e} > {allowed:.3e}"
        );
        worst = worst.max(rel / allowed);
        if x.abs() <= 12.0 {
            worst_small = worst_small.max(rel);
        }
    };
    let mut prev = 0.0f32;
    for i in 0..=1_757_000 {
        let x = -87.0 + i as f32 * 1e-4;
        check(x);
        let e = arith::exp_f32(x);
        assert!(e >= prev, "not monotone at {x}");
        prev = e;
    }
    let mut b = 0u32;
    while b < 87.0f32.to_bits() {
        check(f32::from_bits(b));
        check(-f32::from_bits(b));
        b += 997;
    }
    println!(
        "exp_f32: worst relative error {worst_small:.3e} on [-12, 12]; {worst:.3} of the bound"
    );
}

/// exp_q16 against f64 over every Q16.16 input in [-12, 0], in LSB (2^-16): at most
/// 0.5 + 2^-13; below -12 exactly 0; above 0 clamped to 1.0 and reported; monotone.
#[test]
fn exp_q16_error_bound() {
    let mut worst = 0.0f64;
    let mut prev = 0;
    for x in arith::EXP_Q16_MIN_ARG..=0 {
        let (got, sat) = arith::exp_q16(x);
        assert!(!sat, "x={x}");
        assert_eq!(got, arith::exp_q16_nonpos(x));
        let want = (x as f64 / 65536.0).exp() * 65536.0;
        worst = worst.max((got as f64 - want).abs());
        assert!(got >= prev, "not monotone at {x}");
        prev = got;
    }
    println!("exp_q16: worst error {worst:.6} LSB on [-12, 0]");
    assert!(worst <= 0.5 + 1.0 / 8192.0, "{worst}");
    for x in (i32::MIN..arith::EXP_Q16_MIN_ARG).step_by(9973) {
        assert_eq!(arith::exp_q16(x), (0, false));
    }
    for x in (1..i32::MAX).step_by(9973) {
        assert_eq!(arith::exp_q16(x), (arith::Q16_ONE, true));
    }
}
