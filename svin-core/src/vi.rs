//! Value iteration as the plan pipeline sees it: the model's parameters converted to the
//! backend once per plan. The kernels live in [`crate::kernels`]: `vi_fast` (the interior fast path, used wherever it is exact) and
//! `vi_reference` (the literal specification of the crate docs: the fallback, the source of
//! the per-cell Q values of the queries, and what the property tests compare against).

#[cfg(all(test, feature = "fixed"))]
pub(crate) use crate::kernels::vi_reference::terms_of;
pub(crate) use crate::kernels::vi_reference::{terms_with, ViOutcome, ViParams};
use crate::model::ModelConfig;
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
}
