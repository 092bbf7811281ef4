//! The caller-owned workspace: all working memory of the planner, and the queries that read
//! the results of the last plan.

use crate::border::Halo;
use crate::error::PlanError;
use crate::model::Capacity;
use crate::scalar::Scalar;
use crate::slice::Job;
use crate::types::{Cell, QValues};
use crate::view::{PlanView, PolicyView, State};

/// All working memory of the planner: line buffers for the reward net, the reward map, two
/// value maps (Jacobi), the policy map and the border values. Caller-owned; `const fn new()` so it can be a
/// `static`. Holds the results of the last successful [`Workspace::plan`].
///
/// - `S`: backend ([`f32`] or `fixed::types::I16F16`).
/// - `H`, `W`: grid capacity; a plan may use any grid up to `H x W`.
/// - `LINES`: line-buffer rows, the reward-net channel capacity: a model needs
///   `sum over layers of kernel * in_channels`
///   ([`Model::line_rows`](crate::Model::line_rows)); each row holds `W` values.
///
/// Size: `size_of = 4 * W * (LINES + 3 * H) + W * H + 8 * (H + W) + state` (640 bytes of
/// state on 64-bit hosts: the last plan's and a sliced plan's cursor), see the crate
/// docs for the shipped instantiations.
///
/// ```
/// use svin_core::{Cell, PlanError, Workspace};
///
/// // 16x16 grids, nets of up to 4 line rows, f32. `new` is `const`, so the flight software
/// // can place a workspace in a `static` (planning needs `&mut`: behind a critical-section
/// // mutex, say); a small one also fits on the stack.
/// type Ws = Workspace<f32, 16, 16, 4>;
/// static IDLE: Ws = Workspace::new();
/// assert_eq!(IDLE.grid(), Err(PlanError::NotPlanned));
/// assert_eq!(IDLE.value(Cell::new(0, 0)), Err(PlanError::NotPlanned));
/// assert_eq!((Ws::CAPACITY.height, Ws::CAPACITY.width, Ws::CAPACITY.lines), (16, 16, 4));
/// assert!(core::mem::size_of::<Ws>() <= 4 * 16 * (4 + 3 * 16) + 16 * 16 + 8 * (16 + 16) + 640);
/// ```
pub struct Workspace<S: Scalar, const H: usize, const W: usize, const LINES: usize> {
    pub(crate) lines: [[S; W]; LINES],
    pub(crate) reward: [[S; W]; H],
    pub(crate) value: [[[S; W]; H]; 2],
    pub(crate) policy: [[u8; W]; H],
    pub(crate) halo: Halo<S, H, W>,
    pub(crate) state: State<S>,
    /// The plan in progress (sliced planning), or the last one done.
    pub(crate) job: Job<S>,
}

impl<S: Scalar, const H: usize, const W: usize, const LINES: usize> Default
    for Workspace<S, H, W, LINES>
{
    fn default() -> Self {
        Self::new()
    }
}

impl<S: Scalar, const H: usize, const W: usize, const LINES: usize> Workspace<S, H, W, LINES> {
    /// Grid and line capacity of this workspace type.
    pub const CAPACITY: Capacity = Capacity {
        height: H,
        width: W,
        lines: LINES,
    };

    /// A zeroed workspace holding no plan. `const`, so it can initialise a `static`.
    ///
    /// ```
    /// use svin_core::{Model, Workspace};
    ///
    /// let bytes = svin_testkit::synthetic_model(8, 16);
    /// let model = Model::parse(&bytes)?;
    /// // The model's grid and line rows must fit the workspace type (`plan` checks it too).
    /// model.check_capacity(Workspace::<f32, 8, 8, 2>::CAPACITY)?;
    /// assert!(model.check_capacity(Workspace::<f32, 4, 4, 2>::CAPACITY).is_err());
    /// let ws = Workspace::<f32, 8, 8, 2>::new();
    /// assert_eq!(ws.grid(), Err(svin_core::PlanError::NotPlanned));
    /// # Ok::<(), svin_core::ModelError>(())
    /// ```
    pub const fn new() -> Self {
        Self {
            lines: [[S::ZERO; W]; LINES],
            reward: [[S::ZERO; W]; H],
            value: [[[S::ZERO; W]; H]; 2],
            policy: [[0; W]; H],
            halo: Halo::new(),
            state: State {
                planned: false,
                height: 0,
                width: 0,
                border: false,
                goal: None,
                cur: 0,
                gamma: S::ZERO,
                step: [S::ZERO; 9],
            },
            job: Job::IDLE,
        }
    }

    /// The results of the last plan, for reading (every query below delegates to it). The
    /// view's type has no capacity in it, so one function serves every workspace type of a
    /// backend (see [`PlanView`]).
    pub fn view(&self) -> PlanView<'_, S> {
        let st = &self.state;
        PlanView {
            reward: self.reward.as_flattened(),
            value: self.value.get(st.cur).map_or(&[][..], |v| v.as_flattened()),
            state: st,
            halo: &self.halo,
            policy: PolicyView {
                policy: self.policy.as_flattened(),
                stride: W,
                planned: st.planned,
                height: st.height,
                width: st.width,
                goal: st.goal,
            },
        }
    }

    /// The backend-free part of the last plan: grid, goal, greedy policy, and the
    /// rollout along it ([`PolicyView::rollout`]).
    pub fn policy(&self) -> PolicyView<'_> {
        self.view().policy
    }

    /// (height, width) of the last successful plan.
    pub fn grid(&self) -> Result<(usize, usize), PlanError> {
        self.policy().grid()
    }

    /// Goal of the last successful plan ([`PlanError::GoalBeyondGrid`] for
    /// [`Goal::Beyond`](crate::Goal::Beyond)).
    pub fn goal(&self) -> Result<Cell, PlanError> {
        self.policy().goal()
    }

    /// R(s) of the last plan.
    pub fn reward(&self, c: Cell) -> Result<S, PlanError> {
        self.view().reward(c)
    }

    /// V_k(s) of the last plan.
    pub fn value(&self, c: Cell) -> Result<S, PlanError> {
        self.view().value(c)
    }

    /// Q_k(s, .) of the last plan (Q from V_k, as in training).
    ///
    /// ```
    /// use svin_core::{Cell, MapInput, Model, PlanOptions, Workspace};
    ///
    /// let bytes = svin_testkit::synthetic_model(8, 16);
    /// let model = Model::parse(&bytes)?;
    /// let image = [0.2f32; 8 * 8];
    /// let mut ws = Workspace::<f32, 8, 8, 2>::new();
    /// ws.plan(&model, &MapInput::new(8, 8, &image), Cell::new(7, 7), &PlanOptions::default())?;
    ///
    /// // In the top-left corner only stay, E, SE and S stay on the grid.
    /// let q = ws.q_values(Cell::new(0, 0))?;
    /// assert_eq!(q.valid, [true, false, false, true, true, true, false, false, false]);
    /// assert_eq!(q.get(1), None);
    /// // The greedy action is the first maximum: SE (4), toward the goal.
    /// assert_eq!(q.greedy(), 4);
    /// assert_eq!(ws.greedy_action(Cell::new(0, 0))?, 4);
    /// # Ok::<(), svin_core::PlanError>(())
    /// ```
    pub fn q_values(&self, c: Cell) -> Result<QValues<S>, PlanError> {
        self.view().q_values(c)
    }

    /// Greedy action at `c` (argmax_a Q_k, lowest index on ties), from the policy map.
    pub fn greedy_action(&self, c: Cell) -> Result<u8, PlanError> {
        self.policy().greedy_action(c)
    }

    /// Copies the reward map (row-major, `height * width`) into `out`.
    pub fn copy_reward_map(&self, out: &mut [S]) -> Result<(), PlanError> {
        self.view().copy_reward_map(out)
    }

    /// Copies V_k (row-major, `height * width`) into `out`.
    ///
    /// ```
    /// use svin_core::{Cell, MapInput, Model, PlanError, PlanOptions, Workspace};
    ///
    /// let bytes = svin_testkit::synthetic_model(8, 16);
    /// let model = Model::parse(&bytes)?;
    /// let image = [0.2f32; 4 * 6];
    /// let mut ws = Workspace::<f32, 8, 8, 2>::new();
    /// ws.plan(&model, &MapInput::new(4, 6, &image), Cell::new(0, 5), &PlanOptions::default())?;
    ///
    /// // The plan's grid, not the workspace's capacity: 4 * 6 values, row-major.
    /// let mut values = [0.0f32; 4 * 6];
    /// ws.copy_value_map(&mut values)?;
    /// assert_eq!(values[2 * 6 + 3], ws.value(Cell::new(2, 3))?);
    /// let mut too_big = [0.0f32; 8 * 8];
    /// assert_eq!(
    ///     ws.copy_value_map(&mut too_big),
    ///     Err(PlanError::OutputSize { expected: 24, found: 64 })
    /// );
    /// # Ok::<(), PlanError>(())
    /// ```
    pub fn copy_value_map(&self, out: &mut [S]) -> Result<(), PlanError> {
        self.view().copy_value_map(out)
    }

    /// Copies the greedy policy map (action indices, row-major) into `out`.
    pub fn copy_policy_map(&self, out: &mut [u8]) -> Result<(), PlanError> {
        self.policy().copy_policy_map(out)
    }
}

#[cfg(all(test, feature = "fixed"))]
mod tests {
    //! `PlanView::q_values` (3x3 neighbourhood) against `terms_of` on the whole value map, bit
    //! for bit and saturation for saturation, on every cell of grids from 1x1 up, in a
    //! workspace whose row stride is larger than the grid. (Here rather than in `view`, which
    //! does not depend on the workspace: the test fills a workspace's maps by hand.)
    use super::Workspace;
    use crate::types::Cell;
    use crate::vi::terms_of;
    use crate::{Scalar, I16F16};
    use proptest::prelude::*;
    use proptest::std_facade::Vec;

    fn check<S: Scalar>(h: usize, w: usize, vals: &[f32], gamma: f32, step: &[f32; 9]) {
        let mut ws = Workspace::<S, 5, 7, 1>::new();
        let mut sat = 0;
        let mut it = vals.iter().cycle();
        for r in 0..5 {
            for c in 0..7 {
                ws.reward[r][c] = S::from_f32(*it.next().unwrap(), &mut sat);
                ws.value[1][r][c] = S::from_f32(*it.next().unwrap(), &mut sat);
            }
        }
        ws.state.planned = true;
        ws.state.height = h;
        ws.state.width = w;
        ws.state.cur = 1;
        ws.state.gamma = S::from_f32(gamma, &mut sat);
        ws.state.step = step.map(|l| S::from_f32(l, &mut sat));
        for r in 0..h {
            for c in 0..w {
                let got = ws.q_values(Cell::new(r as u16, c as u16)).unwrap();
                let mut want_sat = 0;
                let (t, valid) = terms_of(
                    &ws.value[1][..],
                    h,
                    w,
                    (r, c),
                    ws.reward[r][c],
                    ws.state.gamma,
                    &ws.state.step,
                    None,
                    &mut want_sat,
                );
                let q = t.map(|t| t.q);
                assert_eq!((got.q, got.valid, got.saturations), (q, valid, want_sat));
            }
        }
    }

    proptest! {
        #[test]
        fn q_values_match_terms_of(
            h in 1usize..=5,
            w in 1usize..=7,
            vals in proptest::collection::vec(-40000.0f32..40000.0, 70),
            gamma in 0.0f32..=1.0,
            step in proptest::array::uniform9(0.0f32..3.0),
        ) {
            let vals: Vec<f32> = vals;
            check::<f32>(h, w, &vals, gamma, &step);
            check::<I16F16>(h, w, &vals, gamma, &step);
        }
    }
}
