//! Sliced planning: a plan as a sequence of bounded steps that the caller runs a budget at a
//! time ([`Workspace::plan_begin`], [`Workspace::plan_advance`]), so that a rate group or a
//! superloop can hold a plan that takes seconds. [`Workspace::plan`] is the same steps run
//! to the end: one code path, the same bits for every way of slicing.

use crate::clock::{PlanStage, StageClock};
use crate::error::{PlanError, Stage};
use crate::kernels::vi_fast::{self, FastVi};
use crate::kernels::vi_policy;
use crate::model::{Model, UpdateRule};
use crate::net::NetCursor;
use crate::scalar::Scalar;
use crate::types::{Cell, Goal, MapInput, PlanOptions, PlanReport};
use crate::validate::check_plan_inputs;
use crate::vi::ViParams;
use crate::view::State;
use crate::workspace::Workspace;

/// Where a plan stands after [`Workspace::plan_begin`] or a [`Workspace::plan_advance`].
///
/// A plan is `steps_max` steps at most: one per reward-net row step (`(layers + 1) *
/// height`: each map row fed, each layer's output row), one to prepare value iteration (the
/// reward check, `V_0` and the per-plan maps), one per value-iteration sweep (k, fewer on
/// early stop), one for the policy map. [`crate::PlanBound`] bounds what each costs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct PlanProgress {
    /// Steps run since the plan began.
    pub steps: u32,
    /// The most steps this plan can take (it takes fewer when value iteration stops early).
    pub steps_max: u32,
    /// The plan's report once it is done (then the queries read its results).
    pub report: Option<PlanReport>,
}

impl PlanProgress {
    /// The plan is done: its results are in the workspace.
    pub fn is_done(&self) -> bool {
        self.report.is_some()
    }
}

/// The stage the next step of a plan belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// No plan begun, or the last one failed.
    Idle,
    /// Reward-net row steps.
    Net,
    /// The reward check, `V_0` and the per-plan maps of value iteration.
    Prepare,
    /// Value-iteration sweeps.
    Sweeps,
    /// Unscaling and the policy map.
    Finish,
    /// The plan is done; its report is kept.
    Done,
}

/// Which model and map a plan was begun on: the addresses and lengths of their data (a
/// model's weights live in its file bytes, so a moved or copied `Model` still matches).
/// [`Workspace::plan_advance`] refuses other inputs ([`PlanError::InputsChanged`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Inputs {
    weights: (usize, usize),
    layers: usize,
    map: (usize, usize, usize, usize),
    border: Option<(usize, usize)>,
}

impl Inputs {
    const NONE: Self = Self {
        weights: (0, 0),
        layers: 0,
        map: (0, 0, 0, 0),
        border: None,
    };

    fn of(model: &Model<'_>, map: &MapInput<'_>) -> Self {
        let at = |s: Option<&[u8]>| s.map_or((0, 0), |w| (w.as_ptr() as usize, w.len()));
        let l = model.layers();
        Self {
            weights: at(l.first().map(|x| x.weights)),
            layers: l.len(),
            map: (
                map.layers.as_ptr() as usize,
                map.layers.len(),
                map.height,
                map.width,
            ),
            border: map.border.map(|b| (b.as_ptr() as usize, b.len())),
        }
    }
}

/// A plan between two steps: everything a step needs that is not in the workspace's maps.
/// [`Job::IDLE`] is all zero bytes, so that a `static` workspace lands in `.bss`, not in
/// flash (no enum with data, no `Option` of a type with a niche).
#[derive(Clone, Copy)]
pub(crate) struct Job<S> {
    phase: Phase,
    /// The report, once `phase` is `Done`.
    report: PlanReport,
    inputs: Inputs,
    goal: Option<Cell>,
    bordered: bool,
    /// Parameters in reward units (policy, queries).
    params: ViParams<S>,
    /// The soft backup's scale `C` (f32, contract v4: the sweeps run on
    /// [`ViParams::soft_domain`]), set by Prepare.
    scale: Option<S>,
    sat: u32,
    net: NetCursor,
    vi: FastVi<S>,
    steps: u32,
    steps_max: u32,
}

impl<S: Scalar> Job<S> {
    /// No plan.
    pub(crate) const IDLE: Self = Self {
        phase: Phase::Idle,
        report: PlanReport {
            iterations: 0,
            early_stopped: false,
            saturations: 0,
        },
        inputs: Inputs::NONE,
        goal: None,
        bordered: false,
        params: ViParams {
            height: 0,
            width: 0,
            gamma: S::ZERO,
            beta: S::ZERO,
            step: [S::ZERO; 9],
            rule: UpdateRule::Soft,
            iterations: 0,
            tol: None,
        },
        scale: None,
        sat: 0,
        net: NetCursor::IDLE,
        vi: FastVi::IDLE,
        steps: 0,
        steps_max: 0,
    };

    fn progress(&self) -> PlanProgress {
        PlanProgress {
            steps: self.steps,
            steps_max: self.steps_max,
            report: (self.phase == Phase::Done).then_some(self.report),
        }
    }
}

impl<S: Scalar, const H: usize, const W: usize, const LINES: usize> Workspace<S, H, W, LINES> {
    /// Begins a plan: checks the inputs as [`Workspace::plan`] does (in its order, with its
    /// errors), converts the parameters and border values, and runs no step yet. The
    /// workspace then holds no plan until [`Workspace::plan_advance`] has run every step.
    /// Bounded: the input checks read each map and border value once.
    ///
    /// ```
    /// use svin_core::{Cell, MapInput, Model, PlanOptions, Workspace};
    ///
    /// let bytes = svin_testkit::synthetic_model(8, 16);
    /// let model = Model::parse(&bytes)?;
    /// let image = [0.2f32; 8 * 8];
    /// let map = MapInput::new(8, 8, &image);
    /// let mut ws = Workspace::<f32, 8, 8, 2>::new();
    ///
    /// // A few steps per control period, until the plan is done.
    /// let mut progress = ws.plan_begin(&model, &map, Cell::new(7, 7), &PlanOptions::default())?;
    /// while !progress.is_done() {
    ///     progress = ws.plan_advance(&model, &map, 4)?;
    /// }
    /// let sliced = ws.value(Cell::new(0, 0))?;
    ///
    /// // The same bits as the one-shot plan.
    /// let report = ws.plan(&model, &map, Cell::new(7, 7), &PlanOptions::default())?;
    /// assert_eq!(progress.report, Some(report));
    /// assert_eq!(ws.value(Cell::new(0, 0))?.to_bits(), sliced.to_bits());
    /// # Ok::<(), svin_core::PlanError>(())
    /// ```
    pub fn plan_begin(
        &mut self,
        model: &Model<'_>,
        map: &MapInput<'_>,
        goal: impl Into<Goal>,
        opts: &PlanOptions,
    ) -> Result<PlanProgress, PlanError> {
        self.state.planned = false;
        self.job = Job::IDLE;
        let goal = goal.into().cell();
        let target = goal.map_or(Goal::Beyond, Goal::Cell);
        check_plan_inputs(model, map, target, opts, Self::CAPACITY)?;
        let (h, w) = (map.height, map.width);
        let mut sat = 0u32;
        let params = ViParams::convert(model.config(), opts, h, w, &mut sat);
        let bordered = self.halo.load(map.border, h, w, &mut sat);
        let net_steps = (model.layers().len() + 1) * h;
        let steps_max = net_steps + usize::from(params.iterations) + 2;
        self.job = Job {
            phase: Phase::Net,
            inputs: Inputs::of(model, map),
            goal,
            bordered,
            params,
            sat,
            net: NetCursor::new::<S>(model.layers()),
            // At most 8 layers of 64 rows and 1024 sweeps: far below u32::MAX.
            steps_max: u32::try_from(steps_max).map_err(|_| PlanError::Internal)?,
            ..Job::IDLE
        };
        Ok(self.job.progress())
    }

    /// Runs up to `budget` more steps of the plan begun by [`Workspace::plan_begin`] (see
    /// [`PlanProgress`] for what a step is) and says where it stands; once it is done, the
    /// results are those [`Workspace::plan`] gives, bit for bit, however it was sliced.
    /// `model` and `map` must be those the plan began with, their contents unchanged
    /// ([`PlanError::InputsChanged`] for another model or map). Errors as `plan`, plus
    /// [`PlanError::NotBegun`]; on error the workspace holds no plan and none is in progress.
    /// A done plan takes no more steps.
    pub fn plan_advance(
        &mut self,
        model: &Model<'_>,
        map: &MapInput<'_>,
        budget: u32,
    ) -> Result<PlanProgress, PlanError> {
        self.plan_advance_timed(model, map, budget, &mut crate::NoClock)
    }

    /// [`Workspace::plan_advance`], calling `clock.mark` at the end of each [`PlanStage`]
    /// after [`PlanStage::Checked`] that it reaches (see [`Workspace::plan_timed`]).
    pub fn plan_advance_timed(
        &mut self,
        model: &Model<'_>,
        map: &MapInput<'_>,
        budget: u32,
        clock: &mut impl StageClock,
    ) -> Result<PlanProgress, PlanError> {
        let mut job = self.job;
        match job.phase {
            Phase::Idle => return Err(PlanError::NotBegun),
            Phase::Done => return Ok(job.progress()),
            _ if job.inputs != Inputs::of(model, map) => {
                self.job = Job::IDLE;
                return Err(PlanError::InputsChanged);
            }
            _ => {}
        }
        let mut left = budget;
        while left > 0 && job.phase != Phase::Done {
            if let Err(e) = self.step(&mut job, model, map, clock) {
                self.job = Job::IDLE;
                self.state.planned = false;
                return Err(e);
            }
            job.steps += 1;
            left -= 1;
        }
        self.job = job;
        Ok(job.progress())
    }

    /// Where the plan in progress (or the last one done) stands; [`PlanError::NotBegun`]
    /// when none was begun or the last one failed.
    pub fn plan_progress(&self) -> Result<PlanProgress, PlanError> {
        match self.job.phase {
            Phase::Idle => Err(PlanError::NotBegun),
            _ => Ok(self.job.progress()),
        }
    }

    /// One step of `job`, then the move to the next stage where this one ends.
    fn step(
        &mut self,
        job: &mut Job<S>,
        model: &Model<'_>,
        map: &MapInput<'_>,
        clock: &mut impl StageClock,
    ) -> Result<(), PlanError> {
        let (h, w) = (map.height, map.width);
        match job.phase {
            Phase::Net => {
                let layers = model.layers();
                self.net_step(&mut job.net, layers, map, job.goal, &mut job.sat)?;
                if job.net.finished(layers.len(), h) {
                    job.phase = Phase::Prepare;
                }
            }
            Phase::Prepare => {
                self.check_reward(h, w)?;
                clock.mark(PlanStage::RewardNet);
                // The f32 soft backup runs on values scaled by C (contract v4): l_a,
                // tolerance and border values scaled here, V_k unscaled after the sweeps.
                let scaled = job.params.soft_domain();
                job.scale = scaled.map(|(c, _)| c);
                if let (Some(c), true) = (job.scale, job.bordered) {
                    self.halo.scale(c);
                }
                let p = scaled.map_or(job.params, |(_, p)| p);
                let halo = self.halo.view(h, w).filter(|_| job.bordered);
                let vi =
                    vi_fast::vi_begin(&p, &self.reward, halo, &mut self.value, &mut self.lines);
                job.phase = if vi.it.finished {
                    Phase::Finish
                } else {
                    Phase::Sweeps
                };
                job.vi = vi;
            }
            Phase::Sweeps => {
                let vi = &mut job.vi;
                let p = job.params.soft_domain().map_or(job.params, |(_, p)| p);
                let halo = self.halo.view(h, w).filter(|_| job.bordered);
                let (reward, value) = (&self.reward, &mut self.value);
                vi_fast::vi_sweep(vi, &p, reward, halo, value, &mut self.lines, &mut job.sat)?;
                if vi.it.finished {
                    job.phase = Phase::Finish;
                }
            }
            Phase::Finish => {
                let out = job.vi.it.out;
                if let Some(c) = job.scale {
                    self.unscale(out.cur, c, (h, w));
                    // Reloaded unscaled for the policy and the queries (f32: nothing to count).
                    self.halo.load(map.border, h, w, &mut 0);
                }
                let halo = self.halo.view(h, w).filter(|_| job.bordered);
                clock.mark(PlanStage::ValueIteration);
                let vk = self.value.get(out.cur).ok_or(PlanError::Internal)?;
                let (reward, policy, lines) = (&self.reward, &mut self.policy, &mut self.lines);
                vi_policy::policy_map(&job.params, reward, halo, vk, policy, lines, &mut job.sat)?;
                clock.mark(PlanStage::Policy);
                self.keep_state(job, out.cur);
                job.report = PlanReport {
                    iterations: out.done,
                    early_stopped: out.early,
                    saturations: job.sat,
                };
                job.phase = Phase::Done;
            }
            Phase::Idle | Phase::Done => return Err(PlanError::Internal),
        }
        Ok(())
    }

    /// V_k = (scaled V_k) / c in value buffer `cur` (contract v4).
    fn unscale(&mut self, cur: usize, c: S, (h, w): (usize, usize)) {
        let mut sat = 0;
        for row in self.value.get_mut(cur).into_iter().flatten().take(h) {
            for v in row.iter_mut().take(w) {
                *v = v.div(c, &mut sat);
            }
        }
    }

    /// The f32 backend refuses a reward map with inf or NaN (Q16.16 values are always finite).
    fn check_reward(&self, h: usize, w: usize) -> Result<(), PlanError> {
        for row in self.reward.iter().take(h) {
            if row.iter().take(w).any(|x| !x.is_finite()) {
                return Err(PlanError::NonFinite {
                    stage: Stage::Reward,
                });
            }
        }
        Ok(())
    }

    /// Records what the queries and the rollout need from a successful plan.
    fn keep_state(&mut self, job: &Job<S>, cur: usize) {
        let p = &job.params;
        self.state = State {
            planned: true,
            height: p.height,
            width: p.width,
            border: job.bordered,
            goal: job.goal,
            cur,
            gamma: p.gamma,
            step: p.step,
        };
    }
}
