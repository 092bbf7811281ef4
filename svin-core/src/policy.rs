//! The greedy policy map: argmax over valid actions of Q_k, for every cell of the grid.

use crate::error::{PlanError, Stage};
use crate::scalar::Scalar;
use crate::types::QValues;
use crate::vi::{q_of, Params};

/// Writes the greedy action of every cell of the `h x w` grid from Q_k (computed from the
/// final value map `vk`). The f32 backend refuses any non-finite Q value.
pub(crate) fn greedy_policy<S: Scalar, const H: usize, const W: usize>(
    policy: &mut [[u8; W]; H],
    reward: &[[S; W]; H],
    vk: &[[S; W]; H],
    p: &Params<S>,
    h: usize,
    w: usize,
    sat: &mut u32,
) -> Result<(), PlanError> {
    for (row, (p_row, r_row)) in policy.iter_mut().zip(reward.iter()).take(h).enumerate() {
        for (col, (a, &r_s)) in p_row.iter_mut().zip(r_row.iter()).take(w).enumerate() {
            let (q, valid) = q_of(&vk[..], h, w, row, col, r_s, p.gamma, &p.step, sat);
            if q.iter()
                .zip(valid.iter())
                .any(|(x, &ok)| ok && !x.is_finite())
            {
                return Err(PlanError::NonFinite {
                    stage: Stage::Policy,
                });
            }
            *a = QValues {
                q,
                valid,
                saturations: 0,
            }
            .greedy();
        }
    }
    Ok(())
}
