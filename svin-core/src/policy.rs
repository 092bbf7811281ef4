//! The greedy policy map: argmax over valid actions of Q_k (lowest index on ties), for every
//! cell of the grid; the f32 backend refuses any non-finite Q value.

use crate::error::PlanError;
use crate::kernels::vi_fast;
use crate::scalar::Scalar;
use crate::vi::ViParams;

/// Writes the greedy action of every cell from Q_k, computed from the final value map `vk`.
/// `scratch` (the line buffers) holds the fast path's gamma-scaled value rows.
pub(crate) fn greedy_policy<S: Scalar, const H: usize, const W: usize>(
    p: &ViParams<S>,
    reward: &[[S; W]; H],
    vk: &[[S; W]; H],
    policy: &mut [[u8; W]; H],
    scratch: &mut [[S; W]],
    sat: &mut u32,
) -> Result<(), PlanError> {
    vi_fast::policy_map(p, reward, vk, policy, scratch, sat)
}
