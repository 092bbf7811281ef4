//! Backend operations of the fast value-iteration kernels: the same primitives as
//! [`crate::Scalar`], without saturation counting. The f32 ones are the Scalar ones; the Q16.16
//! ones are exact only while nothing saturates, which [`ViOps::proven_bound`] guarantees
//! before a sweep uses them (else the sweep counts, [`super::vi_arith::Counting`]).

/// beta as the factored soft loop applies it (the loop takes the variant as a const
/// parameter, so that no cell tests it).
#[derive(Clone, Copy)]
pub enum BetaMul<S> {
    /// beta is 1: `beta * d` is `d`.
    One,
    /// beta is `2^k`, `1 <= k <= 14` ([`ViOps::beta_shift`]): the product is a shift.
    Shift(u32),
    /// Any other beta: the contract's product.
    By(S),
}

impl<S: ViOps> BetaMul<S> {
    /// `None` (beta 1) or beta, as the cheapest exact form of the product.
    #[inline]
    pub fn of(beta: Option<S>) -> Self {
        match beta {
            None => Self::One,
            Some(b) => S::beta_shift(b).map_or(Self::By(b), Self::Shift),
        }
    }
}

/// Fast-kernel primitives (sealed through [`Scalar`]; implemented for f32 and Q16.16).
pub trait ViOps: Copy + PartialOrd {
    /// True for f32: `+0` and `-0` compare equal but differ in bits, so a reordered max
    /// must recheck zero results.
    const SIGNED_ZERO: bool;
    /// Whether Proven sweeps read `l_g R(s)` from maps computed once per plan
    /// (`vi_fast::GroupMaps`) rather than multiplying per cell: measured on the M4F, Q16.16
    /// soft 295.7 -> 282.1 and hard 64.4 -> 48.8 instructions per cell-iteration, f32
    /// (one VMUL per product) soft 252.7 -> 260.9 and hard 56.3 -> 66.7.
    const GROUP_MAPS: bool;
    /// `self + rhs`.
    fn add_u(self, rhs: Self) -> Self;
    /// `self - rhs`.
    fn sub_u(self, rhs: Self) -> Self;
    /// `self * rhs`.
    fn mul_u(self, rhs: Self) -> Self;
    /// `l * r` for a step weight `l`, the cheapest exact way (Q16.16: `r` itself when `l` is 1).
    fn step_times(l: Self, r: Self) -> Self;
    /// The backend's soft-backup exp for `self <= 0` ([`crate::Scalar::exp`]; f32: of the
    /// scaled argument).
    fn exp_nonpos(self) -> Self;
    /// What one action of a soft backup needs besides W: derived once per cell and group
    /// from the group's `l_g R(s)` and the max `m`: `m - l_g R(s)` on both backends (f32:
    /// the contract's `d = w - (m - lr)` is then one subtraction per action).
    type SoftGroup: Copy;
    /// The running sums of a soft backup.
    type SoftSums: Copy;
    /// [`ViOps::SoftGroup`] of a cell.
    fn soft_group(lr: Self, m: Self) -> Self::SoftGroup;
    /// Empty sums.
    const SOFT_START: Self::SoftSums;
    /// Adds the term of the action with `Q = l_g R(s) + w`: `e = exp(beta * d)` to the sum
    /// of e and `e * d` to the other, `d` as the contract forms it (f32 `w - (m - l_g R)`,
    /// Q16.16 `Q - m`), bit for bit as the reference's unsaturated sequence (beta `None`
    /// means 1).
    fn soft_add(
        sums: Self::SoftSums,
        g: Self::SoftGroup,
        w: Self,
        m: Self,
        beta: BetaMul<Self>,
    ) -> Self::SoftSums;
    /// `Some(k)` when `beta * x` is exactly `x` shifted left by `k` for every argument the
    /// soft backup multiplies (Q16.16: beta = 2^k, 1 <= k <= 14); f32 has none (its soft
    /// sweeps run with beta folded into the scale, contract v4).
    fn beta_shift(_beta: Self) -> Option<u32> {
        None
    }
    /// `m + sq / se`.
    fn soft_value(sums: Self::SoftSums, m: Self) -> Self;
    /// `self / se` for `self <= 0` and `se >= 1` (the soft backup's division).
    fn div_nonpos(self, se: Self) -> Self;
    /// `self == 0` (either sign).
    fn is_zero(self) -> bool;
    /// Same bit pattern (f32: `-0` differs from `+0`).
    fn same_bits(self, other: Self) -> bool;
    /// `acc` turned non-finite when `v` is (f32: `acc + (v - v)`; Q16.16: `acc`).
    fn finite_acc(acc: Self, v: Self) -> Self;
    /// Magnitude as an integer, monotone in |x| (Q16.16: `|bits|`; f32: the bits of |x|,
    /// NaN above infinity).
    fn magnitude(self) -> u64;
    /// The padded path's W value for an action off the grid where there is no border value:
    /// its Q is below every real Q and its soft term is exactly zero (e = +0, e * d = -0 or
    /// +0), so the factored backups over all nine actions give the reference's bits over the
    /// valid ones. `Some` only when that is proven from `lr_max` (bound on every |l_a R(s)|),
    /// `w_max` (bound on every |V_n(s)| and |B|, f32: on |B|) and beta, all as
    /// [`ViOps::magnitude`]; else the sweep keeps its unpadded path.
    fn off_grid(lr_max: u64, w_max: u64, beta: Self) -> Option<Self>;
    /// With |l_a R(s)| <= `lr_max` and |V_n(s)| <= `v_max` for every cell: `Some(bound on
    /// |V_{n+1}|)` when no primitive of the sweep (its Q values, backups, policy and
    /// early-stop differences) can saturate, `None` when that is not proven.
    fn proven_bound(lr_max: u64, v_max: u64, gamma: Self, beta: Self, soft: bool) -> Option<u64>;
}

impl ViOps for f32 {
    const SIGNED_ZERO: bool = true;
    const GROUP_MAPS: bool = false;
    #[inline(always)]
    fn add_u(self, rhs: Self) -> Self {
        self + rhs
    }
    #[inline(always)]
    fn sub_u(self, rhs: Self) -> Self {
        self - rhs
    }
    #[inline(always)]
    fn mul_u(self, rhs: Self) -> Self {
        self * rhs
    }
    #[inline(always)]
    fn step_times(l: Self, r: Self) -> Self {
        l * r
    }
    #[inline(always)]
    fn exp_nonpos(self) -> Self {
        crate::arith::exp_f32_scaled(self)
    }
    type SoftGroup = f32;
    type SoftSums = (f32, f32);
    #[inline(always)]
    fn soft_group(lr: Self, m: Self) -> f32 {
        m - lr
    }
    const SOFT_START: (f32, f32) = (0.0, 0.0);
    #[inline(always)]
    fn soft_add((se, sq): (f32, f32), g: f32, w: f32, _m: f32, beta: BetaMul<f32>) -> (f32, f32) {
        let d = w - g;
        let bd = match beta {
            BetaMul::One => d,
            BetaMul::By(b) => b * d,
            // Not produced for f32 (`beta_shift` is None); 2^k * d is the same product.
            BetaMul::Shift(k) => f32::from_bits((127 + k.min(127)) << 23) * d,
        };
        let e = bd.exp_nonpos();
        (se + e, sq + e * d)
    }

    #[inline(always)]
    fn soft_value((se, sq): (f32, f32), m: f32) -> f32 {
        m + sq / se
    }
    #[inline(always)]
    fn div_nonpos(self, se: Self) -> Self {
        self / se
    }
    #[inline(always)]
    fn is_zero(self) -> bool {
        self == 0.0
    }
    #[inline(always)]
    fn same_bits(self, other: Self) -> bool {
        self.to_bits() == other.to_bits()
    }
    #[inline(always)]
    #[allow(clippy::eq_op)] // v - v is 0 for finite v and NaN otherwise: the point
    fn finite_acc(acc: Self, v: Self) -> Self {
        acc + (v - v)
    }
    #[inline(always)]
    fn magnitude(self) -> u64 {
        u64::from(self.to_bits() & 0x7fff_ffff)
    }
    /// -2^120, when |l_a R(s)| <= 2^96 and |B| <= 2^96 (in the soft backup's scaled domain,
    /// contract v4: the scaled l_a, R and B the sweeps read). Then for every plan
    /// (k < 2^16): a soft backup is a softmax-weighted mean of its Q values, so with rounding
    /// |V_{n+1}| <= A (1 + 40 u) for A = max |Q| (u = 2^-24), and |V_n| <= 2 n (2^96 + 2^96)
    /// < 2^114; every real |Q| < 2^115. The sentinel's Q and d = w - (m - l_a R) are within
    /// 2^-4 of -2^120 (finite, below every real Q); the exp's t = trunc(d) saturates to
    /// -2^31 (beta is folded into the scale), so e = +0, and e * d = -0 leaves both sums'
    /// bits as they were. The hard backup only needs the sentinel's Q below every real Q.
    fn off_grid(lr_max: u64, w_max: u64, _beta: Self) -> Option<Self> {
        const LIMIT: u64 = (127 + 96) << 23; // bits of 2^96
        let ok = lr_max <= LIMIT && w_max <= LIMIT;
        ok.then_some(f32::from_bits(0xfb80_0000)) // -2^120
    }
    #[inline(always)]
    fn proven_bound(_: u64, _: u64, _: Self, _: Self, _: bool) -> Option<u64> {
        Some(0)
    }
}

#[cfg(feature = "fixed")]
mod q16 {
    use super::{BetaMul, ViOps};
    use crate::arith::{exp_q16_nonpos, exp_q16_of_neg};
    use crate::kernels::vi_div::div_q16_nonpos;
    use fixed::types::I16F16;

    impl ViOps for I16F16 {
        const SIGNED_ZERO: bool = false;
        const GROUP_MAPS: bool = true;
        #[inline(always)]
        fn add_u(self, rhs: Self) -> Self {
            I16F16::from_bits(self.to_bits().wrapping_add(rhs.to_bits()))
        }
        #[inline(always)]
        fn sub_u(self, rhs: Self) -> Self {
            I16F16::from_bits(self.to_bits().wrapping_sub(rhs.to_bits()))
        }
        #[inline(always)]
        fn mul_u(self, rhs: Self) -> Self {
            // mul_q16 without the clamp: (a * b + 2^15) >> 16 on the exact product.
            let p = i64::from(self.to_bits()) * i64::from(rhs.to_bits());
            I16F16::from_bits(((p + (1 << 15)) >> 16) as i32)
        }
        #[inline(always)]
        fn step_times(l: Self, r: Self) -> Self {
            // mul_q16(1.0, r) == r exactly.
            if l == I16F16::ONE {
                r
            } else {
                l.mul_u(r)
            }
        }
        #[inline(always)]
        fn exp_nonpos(self) -> Self {
            I16F16::from_bits(exp_q16_nonpos(self.to_bits()))
        }
        /// `m - l_g R(s)`: then `u = -(Q - m) = (m - l_g R) - w` is one subtraction.
        type SoftGroup = i32;
        /// (sum of e, sum of -(e * d)), both >= 0.
        type SoftSums = (i32, u32);
        #[inline(always)]
        fn soft_group(lr: Self, m: Self) -> i32 {
            m.to_bits().wrapping_sub(lr.to_bits())
        }
        const SOFT_START: (i32, u32) = (0, 0);
        /// With `u = -d >= 0` (no wrap under a proven bound): `-mul_q16(beta, d)` is
        /// `(beta * u + 2^15 - 1) >> 16` (for beta = 2^k, `u << k`: [`ViOps::beta_shift`]) and
        /// `-mul_q16(e, d)` is `(e * u + 2^15 - 1) >> 16` (negating a floor of
        /// `(p + 2^15) / 2^16`), the latter split at bit 16 so that both products fit 32 bits
        /// (e <= 2^16, u < 2^31).
        #[inline(always)]
        fn soft_add(
            (se, su): (i32, u32),
            g: i32,
            w: Self,
            _m: Self,
            beta: BetaMul<Self>,
        ) -> (i32, u32) {
            let u = g.wrapping_sub(w.to_bits()) as u32;
            let x = match beta {
                BetaMul::One => u,
                BetaMul::Shift(k) => u.wrapping_shl(k),
                BetaMul::By(b) => {
                    ((u64::from(b.to_bits() as u32) * u64::from(u) + 0x7fff) >> 16) as u32
                }
            };
            let e = exp_q16_of_neg(x) as u32;
            let t = e * (u >> 16) + ((e * (u & 0xffff) + 0x7fff) >> 16);
            (se.wrapping_add(e as i32), su.wrapping_add(t))
        }
        /// beta bits `2^(16 + k)`: `(2^(16+k) * u + 2^15 - 1) >> 16` is `u * 2^k` (the low 16
        /// bits of the product are 0 and the constant is below 2^16), and its truncation to
        /// 32 bits is `u << k` in u32; M4F: one LSL instead of UMULL and four more
        /// instructions per action.
        fn beta_shift(beta: Self) -> Option<u32> {
            let bits = beta.to_bits();
            (1..=14)
                .find(|&k| bits == 1 << (16 + k))
                .map(|k: i32| k as u32)
        }
        #[inline(always)]
        fn soft_value((se, su): (i32, u32), m: Self) -> Self {
            let sq = I16F16::from_bits((su as i32).wrapping_neg());
            m.add_u(sq.div_nonpos(I16F16::from_bits(se)))
        }
        #[inline(always)]
        fn div_nonpos(self, se: Self) -> Self {
            I16F16::from_bits(div_q16_nonpos(self.to_bits(), se.to_bits()))
        }
        #[inline(always)]
        fn is_zero(self) -> bool {
            self.to_bits() == 0
        }
        #[inline(always)]
        fn same_bits(self, other: Self) -> bool {
            self.to_bits() == other.to_bits()
        }
        #[inline(always)]
        fn finite_acc(acc: Self, _v: Self) -> Self {
            acc
        }
        #[inline(always)]
        fn magnitude(self) -> u64 {
            u64::from(self.to_bits().unsigned_abs())
        }
        /// -16384.0 (bits -2^30), when A = lr_max + w_max + 1 < 2^28 (gamma <= 1, so every
        /// real |Q| <= A) and beta's bits are in [97, 2^17]. The sentinel's Q = l_a R - 2^30
        /// does not wrap and is below -A. Its soft term: u = (m - l_a R) + 2^30 is in
        /// [2^29, 2^30 + 2^29], and so is above exp's cutoff 12 * 2^16, also scaled by beta
        /// ((beta * u) >> 16 is in (12 * 2^16, 2^32): no truncation to 32 bits); e = 0 adds 0
        /// to both sums.
        fn off_grid(lr_max: u64, w_max: u64, beta: Self) -> Option<Self> {
            let a = lr_max + w_max + 1;
            let beta_ok = (97..=1 << 17).contains(&beta.to_bits());
            (a < 1 << 28 && beta_ok).then_some(I16F16::from_bits(-(1 << 30)))
        }
        /// A = lr_max + |gamma V|max bounds every |Q| (mul_q16 rounds by at most one unit).
        /// Hard: V_{n+1} is in [-A, A]. Soft: d = Q - m is in [-2A, 0] and beta * d needs
        /// beta * 2A < 2^47; each |e * d| is at most 2A and at most [`soft_term_bound`], so
        /// V_{n+1} = m + sq / se is within A + 9 * min(2A, that) of 0. The early-stop
        /// difference adds |V_n|. Everything must stay below 2^31.
        fn proven_bound(
            lr_max: u64,
            v_max: u64,
            gamma: Self,
            beta: Self,
            soft: bool,
        ) -> Option<u64> {
            const LIMIT: u64 = 1 << 31;
            let gamma = u64::from(gamma.to_bits().unsigned_abs());
            let a = lr_max + ((gamma * v_max) >> 16) + 1;
            let next = if soft {
                let beta = u64::from(beta.to_bits().unsigned_abs());
                if 2 * a >= LIMIT || beta * 2 * a >= (1 << 47) - (1 << 16) {
                    return None;
                }
                a + 9 * soft_term_bound(beta).min(2 * a)
            } else {
                a
            };
            (next + v_max < LIMIT).then_some(next)
        }
    }

    /// Bound on |e * d| (Q16.16 bits) in a soft term with inverse temperature `beta` (bits
    /// b > 0). With D = |d| bits: beta * d rounds to within half a unit, exp_q16 is within
    /// half a unit and is 0 below -12, so |e * d| is at most
    /// `D e^(-bD/2^32) (1 + 2^-16) + D / 2^16 + 1/2` with `bD / 2^32 <= 12 + 2^-17`. The
    /// first term is at most 2^32 / (e b), the second at most (12 * 2^16 + 1) / b, and
    /// 1.6e9 > 2^32 / 2.7 + 2^20.
    pub(super) fn soft_term_bound(beta: u64) -> u64 {
        1_600_000_000u64
            .checked_div(beta)
            .map_or(u64::MAX, |t| t + 3)
    }
}

#[cfg(all(test, feature = "fixed"))]
mod tests {
    use super::{BetaMul, ViOps};
    use crate::arith::{exp_q16, mul_q16};
    use fixed::types::I16F16;

    /// f32 sentinel at the limits `off_grid` admits (|l_a R|, |B| = 2^96 in the scaled
    /// domain, every real Q and max within 2^115): its Q is below every real Q and its soft
    /// term leaves both sums' bits as they were; one step past a limit, no sentinel.
    #[test]
    fn f32_sentinel_vanishes_at_its_limits() {
        let lim = 2f32.powi(96);
        let bits = |x: f32| u64::from(x.to_bits());
        let off = f32::off_grid(bits(lim), bits(lim), 1.0).expect("at the limits");
        let above = f32::from_bits(lim.to_bits() + 1);
        assert!(f32::off_grid(bits(above), bits(lim), 1.0).is_none());
        assert!(f32::off_grid(bits(lim), bits(above), 1.0).is_none());
        let real = 2f32.powi(115);
        for lr in [-lim, -1.0, 0.0, lim] {
            for m in [-real, -1.0, -0.0, 0.0, 1.0, real] {
                assert!(lr + off < -real);
                for sums in [(1.0f32, 0.0f32), (1.0, -0.0), (9.0, -real)] {
                    let (se, sq) =
                        f32::soft_add(sums, f32::soft_group(lr, m), off, m, BetaMul::One);
                    assert_eq!(
                        (se.to_bits(), sq.to_bits()),
                        (sums.0.to_bits(), sums.1.to_bits())
                    );
                }
            }
        }
    }

    /// Q16.16 sentinel at the limits `off_grid` admits (lr_max + w_max + 1 = 2^28 - 1, beta
    /// bits 97 to 2^17): below every real Q, exp term exactly 0; one step past, no sentinel.
    #[test]
    fn q16_sentinel_vanishes_at_its_limits() {
        let (lr_max, w_max) = (1u64 << 27, (1u64 << 27) - 2);
        let q = I16F16::from_bits;
        let off = I16F16::off_grid(lr_max, w_max, q(97)).expect("at the limits");
        assert!(I16F16::off_grid(lr_max, w_max + 1, q(97)).is_none());
        assert!(I16F16::off_grid(lr_max, w_max, q(96)).is_none());
        assert!(I16F16::off_grid(lr_max, w_max, q((1 << 17) + 1)).is_none());
        let a = (lr_max + w_max + 1) as i32;
        let lr_max = lr_max as i32;
        for lr in [-lr_max, -1, 0, lr_max] {
            for m in [-a, -1, 0, 1, a] {
                for beta in [97, 1000, 1 << 16, 1 << 17] {
                    assert!(lr + off.to_bits() < -a);
                    for sums in [(1 << 16, 0u32), (9 << 16, 12345)] {
                        let g = I16F16::soft_group(q(lr), q(m));
                        assert_eq!(
                            I16F16::soft_add(sums, g, off, q(m), BetaMul::of(Some(q(beta)))),
                            sums
                        );
                    }
                }
            }
        }
    }

    /// The shift form of beta = 2^k gives the product's bits for every `u` (a sweep of u32
    /// and its edges), and only powers 2^1 to 2^14 take it.
    #[test]
    fn q16_beta_shift_is_the_product() {
        let q = I16F16::from_bits;
        for k in 1..=14u32 {
            let beta = q(1 << (16 + k));
            assert_eq!(I16F16::beta_shift(beta), Some(k));
            let us = (0..=u32::MAX)
                .step_by(65_521)
                .chain([1, 0x7fff, 0x8000, u32::MAX]);
            for u in us {
                let g = u as i32;
                let sums = (1 << 16, 7u32);
                let by = I16F16::soft_add(sums, g, q(0), q(0), BetaMul::By(beta));
                let shift = I16F16::soft_add(sums, g, q(0), q(0), BetaMul::Shift(k));
                assert_eq!(by, shift, "beta 2^{k}, u {u}");
            }
        }
        for bits in [
            1 << 16,
            1 << 15,
            3 << 16,
            1 << 31,
            -(1 << 17),
            (1 << 17) + 1,
        ] {
            assert_eq!(I16F16::beta_shift(q(bits)), None, "beta bits {bits}");
        }
    }

    /// Largest |e * d| (Q16.16 bits) of a soft term, d = -big, over the |d| that matter:
    /// a dense range, every |d| around the analytic maximum 2^32 / beta, and a geometric
    /// sweep up to 2^31.
    fn worst_term(beta: i32) -> u64 {
        let peak = (1i64 << 32) / i64::from(beta);
        let dense = 0..1i64 << 16;
        let near = (peak - 5000).max(0)..(peak + 5000).min(1 << 31);
        let sweep = (0..310).map(|i| (1.07f64.powi(i)) as i64);
        let mut worst = 0u64;
        for big in dense.chain(near).chain(sweep).filter(|&d| d < 1 << 31) {
            let d = -(big as i32);
            let (x, _) = mul_q16(beta, d);
            let (e, _) = exp_q16(x);
            let (ed, _) = mul_q16(e, d);
            worst = worst.max(u64::from(ed.unsigned_abs()));
        }
        worst
    }

    #[test]
    fn soft_term_bound_holds() {
        for beta in [
            1,
            7,
            100,
            3277,
            32768,
            65536,
            65537,
            10 << 16,
            1 << 22,
            i32::MAX,
        ] {
            let bound = super::q16::soft_term_bound(beta as u64);
            let worst = worst_term(beta);
            assert!(
                worst <= bound,
                "beta bits {beta}: |e d| = {worst} > {bound}"
            );
            // The bound is tight enough to matter: within 3x of the worst term.
            assert!(
                bound <= 3 * worst.max(1) + 3,
                "beta bits {beta}: {bound} vs {worst}"
            );
        }
        // beta = 1.0: |e d| <= 1/e (0.37), far below the 2A of the old bound.
        assert!(super::q16::soft_term_bound(65536) < 25_000);
    }
}
