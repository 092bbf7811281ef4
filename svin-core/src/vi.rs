//! Value iteration as the plan pipeline sees it: the model's parameters converted to the
//! backend once per plan. The kernels live in [`crate::kernels`]: `vi_fast` (the interior fast path, used wherever it is exact) and
//! `vi_reference` (the literal specification of the crate docs: the fallback, the source of
//! the per-cell Q values of the queries, and what the property tests compare against).

#[cfg(all(test, feature = "fixed"))]
pub(crate) use crate::kernels::vi_reference::terms_of;
pub(crate) use crate::kernels::vi_reference::{terms_with, ViParams};
use crate::model::{ModelConfig, UpdateRule};
use crate::scalar::Scalar;
use crate::types::PlanOptions;

impl<S: Scalar> ViParams<S> {
    /// Converts gamma, beta, every l_a, then the tolerance, in that order (the order their
    /// saturations are counted in), for an `h x w` grid.
    pub(crate) fn convert(
        cfg: &ModelConfig,
        opts: &PlanOptions,
        h: usize,
        w: usize,
        sat: &mut u32,
    ) -> Self {
        let gamma = S::from_f32(cfg.gamma, sat);
        let beta = S::from_f32(cfg.beta, sat);
        let mut step = [S::ZERO; 9];
        for (s, &l) in step.iter_mut().zip(cfg.step_weights.iter()) {
            *s = S::from_f32(l, sat);
        }
        let tol = opts.early_stop_tol.map(|t| S::from_f32(t, sat));
        Self {
            height: h,
            width: w,
            gamma,
            beta,
            step,
            rule: cfg.update,
            iterations: cfg.iterations,
            tol,
        }
    }

    /// The parameters the soft backup's sweeps run on in a scaled domain (crate docs,
    /// contract v4), with the scale `C` ([`Scalar::soft_scale`]): every `l_a` and the
    /// tolerance times `C` (one product each), beta 1. `None` for the hard backup and for
    /// backends that run in reward units (Q16.16).
    pub(crate) fn soft_domain(&self) -> Option<(S, Self)> {
        let c = S::soft_scale(self.beta).filter(|_| self.rule == UpdateRule::Soft)?;
        let mut sat = 0;
        let scaled = Self {
            beta: S::ONE,
            step: self.step.map(|l| c.mul(l, &mut sat)),
            tol: self.tol.map(|t| c.mul(t, &mut sat)),
            ..*self
        };
        Some((c, scaled))
    }
}
