//! The contract's literal convolution (one output at a time, every tap tested against the
//! grid), and the property test that the fast kernel matches it bit for bit.

#[cfg(test)]
use super::layer_weight_bound;
use super::{conv_channel_row, ConvRows, Epilogue, LastChannel};
use crate::model::Activation;
use crate::{PlanError, Scalar};

/// Output row `rows.out_row` of one channel, literally as the crate docs state it.
pub(crate) fn reference_channel_row<S: Scalar, const W: usize>(
    rows: &ConvRows<'_, S, W>,
    weights: &[u8],
    epilogue: &Epilogue<S>,
    dst: &mut [S; W],
    sat: &mut u32,
) -> Result<(), PlanError> {
    let (k, o, h, w, cin) = (
        rows.kernel,
        rows.out_row,
        rows.height,
        rows.width,
        rows.in_channels,
    );
    let p = k / 2;
    for (x, d) in dst.iter_mut().take(w).enumerate() {
        let mut acc = S::ACC_ZERO;
        for (ci, wci) in weights.chunks_exact((k * k).max(1)).enumerate() {
            for (ky, wrow) in wci.chunks_exact(k.max(1)).enumerate() {
                let yy = (o + ky).wrapping_sub(p);
                if yy >= h {
                    continue;
                }
                let slot = yy.checked_rem(k).ok_or(PlanError::Internal)? * cin + ci;
                let srow = rows.pool.get(slot).ok_or(PlanError::Internal)?;
                for (kx, &wb) in wrow.iter().enumerate() {
                    let xx = (x + kx).wrapping_sub(p);
                    if xx >= w {
                        continue;
                    }
                    if let Some(&v) = srow.get(xx) {
                        acc = S::mac(acc, wb as i8, v);
                    }
                }
            }
        }
        *d = epilogue.apply(acc, sat);
    }
    Ok(())
}

#[cfg(all(test, feature = "fixed"))]
mod tests {
    use super::*;
    use fixed::types::I16F16;
    use proptest::prelude::*;
    // proptest's re-exports of alloc types: this crate stays `no_std` even in its tests.
    use proptest::std_facade::{vec, Vec};

    /// Widest grid the test uses: several tiles (8 or 16 columns) plus a partial one.
    const CAP: usize = 72;

    /// One random layer, ring and output row.
    #[derive(Debug, Clone)]
    struct Case {
        kernel: usize,
        cin: usize,
        height: usize,
        width: usize,
        out_row: usize,
        weights: Vec<u8>,
        scale: f32,
        bias: f32,
        relu: bool,
        /// Raw ring values: f32 input and, as bits, Q16.16 input.
        pool: Vec<u32>,
        /// The last channel is a one-hot goal layer at this cell (`Some(None)`: all zero),
        /// which the fast kernel is told and the literal one is not.
        one_hot: Option<Option<(usize, usize)>>,
    }

    fn case() -> impl Strategy<Value = Case> {
        let dims = (
            prop::sample::select(vec![1usize, 3, 5, 7]),
            1usize..=5,
            1usize..=12,
            prop_oneof![1usize..=10, 1usize..=CAP],
        );
        dims.prop_flat_map(|(kernel, cin, height, width)| {
            let n_w = cin * kernel * kernel;
            let n_pool = kernel * cin * CAP;
            (
                0..height,
                prop::collection::vec(any::<u8>(), n_w),
                prop_oneof![1e-4f32..0.1, 0.1f32..4.0, 1e3f32..1e5],
                -8.0f32..8.0,
                any::<bool>(),
                prop::collection::vec(any::<u32>(), n_pool),
                prop::option::of(prop::option::of((0..height, 0..width))),
            )
                .prop_map(
                    move |(out_row, weights, scale, bias, relu, pool, one_hot)| Case {
                        kernel,
                        cin,
                        height,
                        width,
                        out_row,
                        weights,
                        scale,
                        bias,
                        relu,
                        pool,
                        one_hot,
                    },
                )
        })
    }

    /// Runs the fast and the reference kernel on `pool`; returns (fast, reference) outputs
    /// with their saturation counts.
    fn both<S: Scalar>(c: &Case, pool: &[[S; CAP]]) -> ((Vec<S>, u32), (Vec<S>, u32)) {
        let rows = ConvRows {
            pool,
            in_channels: c.cin,
            kernel: c.kernel,
            out_row: c.out_row,
            height: c.height,
            width: c.width,
            last: c.one_hot.map_or(LastChannel::Dense, LastChannel::OneHot),
        };
        let mut s = 0;
        let epilogue = Epilogue {
            scale: S::scale_from_f32(c.scale, &mut s),
            bias: S::from_f32(c.bias, &mut s),
            activation: if c.relu {
                Activation::Relu
            } else {
                Activation::Identity
            },
        };
        let (mut fast, mut fast_sat) = ([S::ZERO; CAP], 0);
        let narrow = rows.fits_narrow(layer_weight_bound(&c.weights, c.weights.len()));
        conv_channel_row(
            &rows,
            &c.weights,
            &epilogue,
            narrow,
            &mut fast,
            &mut fast_sat,
        )
        .unwrap();
        let (mut lit, mut lit_sat) = ([S::ZERO; CAP], 0);
        reference_channel_row(&rows, &c.weights, &epilogue, &mut lit, &mut lit_sat).unwrap();
        (
            (fast[..c.width].to_vec(), fast_sat),
            (lit[..c.width].to_vec(), lit_sat),
        )
    }

    /// The ring of `c` (slot `(y % kernel) * cin + ci` holds row y, channel ci, for the rows
    /// under the kernel of `out_row`), its values converted by `conv`; with
    /// [`Case::one_hot`], the last channel is 0 everywhere but 1 at the goal cell.
    fn rings<S: Scalar>(c: &Case, conv: impl Fn(u32) -> S) -> Vec<[S; CAP]> {
        let mut pool: Vec<[S; CAP]> = c
            .pool
            .chunks_exact(CAP)
            .map(|r| {
                let mut row = [S::ZERO; CAP];
                for (d, &x) in row.iter_mut().zip(r) {
                    *d = conv(x);
                }
                row
            })
            .collect();
        if let Some(goal) = c.one_hot {
            let p = c.kernel / 2;
            let under = (0..c.kernel).map(|ky| (c.out_row + ky).wrapping_sub(p));
            for y in under.filter(|&y| y < c.height) {
                let slot = (y % c.kernel) * c.cin + c.cin - 1;
                for (x, v) in pool[slot].iter_mut().enumerate() {
                    *v = if goal == Some((y, x)) {
                        S::ONE
                    } else {
                        S::ZERO
                    };
                }
            }
        }
        pool
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(crate::kernels::proptest_cases(2000)))]

        /// f32: inputs of every magnitude a layer sees (activations up to ~1e3, signed).
        #[test]
        fn fast_conv_matches_reference_f32(c in case()) {
            let pool = rings(&c, |x| (x as i32 as f32) * 1e-6);
            let ((fast, _), (reference, _)) = both::<f32>(&c, &pool);
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            prop_assert_eq!(bits(&fast), bits(&reference));
        }

        /// Q16.16 on raw bit patterns (any magnitude up to saturation): outputs and saturation
        /// counts equal.
        #[test]
        fn fast_conv_matches_reference_q16(c in case()) {
            let pool = rings(&c, |x| I16F16::from_bits(x as i32));
            let (fast, reference) = both::<I16F16>(&c, &pool);
            prop_assert_eq!(fast, reference);
        }

        /// Q16.16 inputs of every scale from a few LSB to the full range, so that both the
        /// i32 and the i64 accumulator run, on both sides of the bound.
        #[test]
        fn fast_conv_matches_reference_q16_scaled(c in case(), shift in 0u32..=28) {
            let pool = rings(&c, |x| I16F16::from_bits((x as i32) >> shift));
            let (fast, reference) = both::<I16F16>(&c, &pool);
            prop_assert_eq!(fast, reference);
        }
    }

    /// At the bound itself: all weights +127 or all -128 and every input the largest `|x|`
    /// with `sum |w| * |x| <= i32::MAX` (the i32 sums reach the edge of i32), then one LSB
    /// more (the i64 path): both equal the literal kernel.
    #[test]
    fn narrow_accumulator_at_the_bound() {
        for (wb, sign) in [(127u8, 1i32), (0x80, 1), (127, -1), (0x80, -1)] {
            let (kernel, cin, width, height) = (3, 4, CAP, 3);
            let n_w = cin * kernel * kernel;
            let sum_w = n_w as i32 * i32::from((wb as i8).unsigned_abs());
            for x in [i32::MAX / sum_w, i32::MAX / sum_w + 1] {
                let c = Case {
                    kernel,
                    cin,
                    height,
                    width,
                    out_row: 1,
                    weights: vec![wb; n_w],
                    scale: 1e-4,
                    bias: 0.0,
                    relu: false,
                    pool: vec![(sign * x) as u32; kernel * cin * CAP],
                    one_hot: None,
                };
                let pool = rings(&c, |x| I16F16::from_bits(x as i32));
                let (fast, reference) = both::<I16F16>(&c, &pool);
                assert_eq!(fast, reference, "w {wb:#x} x {}", sign * x);
            }
        }
    }
}
