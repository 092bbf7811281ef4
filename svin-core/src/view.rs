//! Views of the last plan's results through flat row-major slices, without the workspace's
//! capacity in their types: [`PolicyView`] (grid, goal and greedy policy, the same for both
//! backends) and [`PlanView`] (that plus the reward and value maps of one backend). One copy
//! of the query code then serves workspaces of every capacity.

use core::num::NonZeroUsize;

use crate::border::BorderValues;
use crate::error::PlanError;
use crate::scalar::Scalar;
use crate::types::{Cell, QValues};
use crate::vi::terms_with;

/// What the last plan left for the queries: a workspace's plan writes it, and the views
/// read it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct State<S> {
    pub(crate) planned: bool,
    pub(crate) height: usize,
    pub(crate) width: usize,
    /// The plan had border values (held in the workspace's `halo`).
    pub(crate) border: bool,
    /// `None`: the goal lies beyond the grid.
    pub(crate) goal: Option<Cell>,
    /// Which of the two value buffers holds V_k.
    pub(crate) cur: usize,
    pub(crate) gamma: S,
    pub(crate) step: [S; 9],
}

/// The backend-free part of a workspace's last plan: its grid, its goal and the greedy
/// policy map (from [`Workspace::policy`](crate::Workspace::policy) or
/// [`PlanView::policy`]), and the rollout along it ([`PolicyView::rollout`]).
/// [`Workspace`](crate::Workspace)'s `grid`, `goal`, `greedy_action` and `copy_policy_map`
/// delegate here.
#[derive(Debug, Clone, Copy)]
pub struct PolicyView<'a> {
    pub(crate) policy: &'a [u8],
    /// Elements per row of the maps (the workspace's width capacity).
    pub(crate) stride: usize,
    pub(crate) planned: bool,
    pub(crate) height: usize,
    pub(crate) width: usize,
    pub(crate) goal: Option<Cell>,
}

/// The results of a workspace's last plan (from [`Workspace::view`](crate::Workspace::view)):
/// the reward and value maps as flat row-major slices with the workspace's row stride, the
/// parameters the Q values need, and the [`PolicyView`]. [`Workspace`](crate::Workspace)'s
/// queries delegate here, so code that serves workspaces of several capacities (the C ABI in
/// svin-ffi) compiles them once per backend instead of once per capacity.
///
/// ```
/// use svin_core::{Cell, MapInput, Model, PlanError, PlanOptions, PlanView, Scalar, Workspace};
///
/// // One function for every workspace capacity (and, generic in `S`, for both backends).
/// fn value_sum<S: Scalar>(v: PlanView<'_, S>) -> Result<f32, PlanError> {
///     let (h, w) = v.policy().grid()?;
///     let mut sum = 0.0;
///     for r in 0..h as u16 {
///         for c in 0..w as u16 {
///             sum += v.value(Cell::new(r, c))?.to_f32();
///         }
///     }
///     Ok(sum)
/// }
///
/// let bytes = svin_testkit::synthetic_model(8, 16);
/// let model = Model::parse(&bytes)?;
/// let image = [0.2f32; 8 * 8];
/// let (map, goal) = (MapInput::new(8, 8, &image), Cell::new(7, 7));
/// let mut small = Workspace::<f32, 8, 8, 2>::new();
/// let mut large = Workspace::<f32, 16, 16, 4>::new();
/// small.plan(&model, &map, goal, &PlanOptions::default())?;
/// large.plan(&model, &map, goal, &PlanOptions::default())?;
/// assert_eq!(value_sum(small.view())?, value_sum(large.view())?);
/// # #[cfg(feature = "fixed")]
/// # {
/// // The Q16.16 backend plans the same model in fixed point.
/// let mut q16 = Workspace::<svin_core::I16F16, 8, 8, 2>::new();
/// q16.plan(&model, &map, goal, &PlanOptions::default())?;
/// assert!((value_sum(q16.view())? - value_sum(small.view())?).abs() < 1.0);
/// # }
/// # Ok::<(), PlanError>(())
/// ```
#[derive(Debug, Clone, Copy)]
pub struct PlanView<'a, S> {
    pub(crate) reward: &'a [S],
    pub(crate) value: &'a [S],
    pub(crate) state: &'a State<S>,
    /// The last plan's border values (answers `None` everywhere without them).
    pub(crate) halo: &'a dyn BorderValues<S>,
    pub(crate) policy: PolicyView<'a>,
}

/// `map[row][col]` of a flat map with `stride` elements per row (`Internal` outside it:
/// never for cells checked against the plan's grid).
fn at<T: Copy>(map: &[T], stride: usize, row: usize, col: usize) -> Result<T, PlanError> {
    row.checked_mul(stride)
        .and_then(|i| i.checked_add(col))
        .filter(|_| col < stride)
        .and_then(|i| map.get(i))
        .copied()
        .ok_or(PlanError::Internal)
}

/// Copies the last plan's `height x width` cells of the flat map `map` into `out` (row-major,
/// exactly `height * width` long, else [`PlanError::OutputSize`]). Total: a plan's grid is
/// never empty, but if the width were 0 the row split would copy nothing (`out` is then
/// empty) instead of panicking.
// Not inlined: one copy per element type serves every map and workspace capacity.
#[inline(never)]
fn copy_rows<T: Copy>(map: &[T], p: &PolicyView<'_>, out: &mut [T]) -> Result<(), PlanError> {
    let (h, w) = p.grid()?;
    let expected = h.saturating_mul(w);
    if out.len() != expected {
        return Err(PlanError::OutputSize {
            expected,
            found: out.len(),
        });
    }
    let Some(width) = NonZeroUsize::new(w) else {
        return Ok(());
    };
    for (row, dst) in out.chunks_exact_mut(width.get()).enumerate() {
        let src = row
            .checked_mul(p.stride)
            .and_then(|start| map.get(start..start.checked_add(w)?))
            .ok_or(PlanError::Internal)?;
        for (d, s) in dst.iter_mut().zip(src) {
            *d = *s;
        }
    }
    Ok(())
}

impl PolicyView<'_> {
    /// [`PlanError::NotPlanned`] unless the workspace holds a successful plan.
    fn planned(&self) -> Result<(), PlanError> {
        if self.planned {
            Ok(())
        } else {
            Err(PlanError::NotPlanned)
        }
    }

    /// `c` as (row, col) indices, checked against the last plan's grid.
    pub(crate) fn check_cell(&self, c: Cell) -> Result<(usize, usize), PlanError> {
        self.planned()?;
        let (r, col) = (usize::from(c.row), usize::from(c.col));
        if r >= self.height || col >= self.width {
            return Err(PlanError::CellOutOfBounds(c));
        }
        Ok((r, col))
    }

    /// (height, width) of the last successful plan.
    pub fn grid(&self) -> Result<(usize, usize), PlanError> {
        self.planned().map(|()| (self.height, self.width))
    }

    /// Goal of the last successful plan ([`PlanError::GoalBeyondGrid`] for
    /// [`Goal::Beyond`](crate::Goal::Beyond)).
    pub fn goal(&self) -> Result<Cell, PlanError> {
        self.planned()?;
        self.goal.ok_or(PlanError::GoalBeyondGrid)
    }

    /// Greedy action at `c` (argmax_a Q_k, lowest index on ties), from the policy map.
    pub fn greedy_action(&self, c: Cell) -> Result<u8, PlanError> {
        let (r, col) = self.check_cell(c)?;
        at(self.policy, self.stride, r, col)
    }

    /// Copies the greedy policy map (action indices, row-major, `height * width`) into `out`.
    pub fn copy_policy_map(&self, out: &mut [u8]) -> Result<(), PlanError> {
        copy_rows(self.policy, self, out)
    }
}

impl<'a, S: Scalar> PlanView<'a, S> {
    /// The backend-free part: grid, goal, greedy policy, rollout.
    pub fn policy(&self) -> PolicyView<'a> {
        self.policy
    }

    /// R(s) of the last plan.
    pub fn reward(&self, c: Cell) -> Result<S, PlanError> {
        let (r, col) = self.policy.check_cell(c)?;
        at(self.reward, self.policy.stride, r, col)
    }

    /// V_k(s) of the last plan.
    pub fn value(&self, c: Cell) -> Result<S, PlanError> {
        let (r, col) = self.policy.check_cell(c)?;
        at(self.value, self.policy.stride, r, col)
    }

    /// Copies the reward map (row-major, `height * width`) into `out`.
    pub fn copy_reward_map(&self, out: &mut [S]) -> Result<(), PlanError> {
        copy_rows(self.reward, &self.policy, out)
    }

    /// Copies V_k (row-major, `height * width`) into `out`.
    pub fn copy_value_map(&self, out: &mut [S]) -> Result<(), PlanError> {
        copy_rows(self.value, &self.policy, out)
    }

    /// Q_k(s, .) of the last plan (Q from V_k, as in training; an action leaving the grid
    /// is valid when the plan had border values and reads them).
    // Not inlined: one copy per backend serves every workspace capacity.
    #[inline(never)]
    pub fn q_values(&self, c: Cell) -> Result<QValues<S>, PlanError> {
        let (r, col) = self.policy.check_cell(c)?;
        let p = &self.policy;
        let r_s = at(self.reward, p.stride, r, col)?;
        let (h, w) = (p.height as isize, p.width as isize);
        let (ri, ci) = (r as isize, col as isize);
        let neighbour = |dr: isize, dc: isize| {
            let (nr, nc) = (ri + dr, ci + dc);
            if (0..h).contains(&nr) && (0..w).contains(&nc) {
                at(self.value, p.stride, nr as usize, nc as usize).ok()
            } else if self.state.border {
                self.halo.at((p.height, p.width), nr, nc)
            } else {
                None
            }
        };
        let mut sat = 0;
        let st = self.state;
        let (t, valid) = terms_with(neighbour, r_s, st.gamma, &st.step, &mut sat);
        Ok(QValues {
            q: t.map(|t| t.q),
            valid,
            saturations: sat,
        })
    }
}
