//! Best-first refinement of the initial box: every piece gets its tube; the piece whose tube
//! failed earliest is bisected and both halves computed again, until every piece is proved,
//! the budget (pieces or seconds) is spent, or the failing pieces are too small to cut.

use super::policy_sets::PolicySets;
use super::tube::{bisect, coarsen, Failure, Tube, TubeRun};
use super::{Property, ReachSettings};
use crate::envs::box_dynamics::BoxDynamics;
use crate::interval::{Iv, IvBox};
use rayon::prelude::*;
use std::time::Instant;

/// One piece of the initial box with its tube.
#[derive(Clone, Debug)]
pub struct Leaf {
    pub init: IvBox,
    pub tube: Tube,
}

/// All pieces of a refinement.
#[derive(Clone, Debug)]
pub struct Refined {
    pub leaves: Vec<Leaf>,
    /// Pieces whose failure ended the search for lack of budget (not of splittable width).
    pub budget_spent: bool,
}

impl Refined {
    /// Every piece proved.
    pub fn proved(&self) -> bool {
        self.leaves.iter().all(|l| l.tube.failure.is_none())
    }
    /// Steps shown safe from every piece.
    pub fn safe_steps(&self, horizon: usize) -> usize {
        self.leaves.iter().map(|l| l.tube.safe_steps(horizon)).min().unwrap_or(horizon)
    }
    /// The earliest failure: its step and why.
    pub fn first_failure(&self) -> Option<(usize, Failure)> {
        self.leaves.iter().filter_map(|l| l.tube.failure).min_by_key(|f| f.0)
    }
    /// The step by which every piece's boxes were all inside the goal.
    pub fn goal_reached_by(&self) -> Option<usize> {
        self.leaves.iter().map(|l| l.tube.goal_reached_by).try_fold(0, |m, g| g.map(|g| m.max(g)))
    }
    /// Boxes stepped in all.
    pub fn box_steps(&self) -> u64 {
        self.leaves.iter().map(|l| l.tube.box_steps).sum()
    }
    /// The union of the pieces' tubes per step, up to the last step every piece computed,
    /// coarsened to `limit` boxes per step.
    pub fn steps(&self, horizon: usize, limit: usize) -> Vec<Vec<IvBox>> {
        let last = self
            .leaves
            .iter()
            .map(|l| if l.tube.failure.is_some() { l.tube.steps.len() - 1 } else { horizon })
            .min()
            .unwrap_or(0);
        (0..=last)
            .map(|t| {
                let all: Vec<IvBox> =
                    self.leaves.iter().filter_map(|l| l.tube.steps.get(t)).flatten().cloned().collect();
                coarsen(&all, limit)
            })
            .collect()
    }
}

/// `init` cut into `split` pieces per dimension.
pub fn split_box(init: &[Iv], split: usize) -> Vec<IvBox> {
    let split = split.max(1);
    let mut out = vec![Vec::new()];
    for v in init {
        // a point dimension (a velocity that starts at 0) is not cut
        let split = if v.width() > 0.0 { split } else { 1 };
        let w = v.width() / split as f64;
        let parts: Vec<Iv> = (0..split)
            .map(|k| Iv::new(v.lo + k as f64 * w, if k + 1 == split { v.hi } else { v.lo + (k + 1) as f64 * w }))
            .collect();
        out = out.into_iter().flat_map(|b: IvBox| parts.iter().map(move |p| [b.clone(), vec![*p]].concat())).collect();
    }
    out
}

/// A piece is not cut further once it is this small relative to the resolution.
const SMALLEST_PIECE: f64 = 1e-4;

/// Refine best-first from `init`: every piece's tube advances in lockstep, one step at a
/// time; a piece whose tube fails at step t is bisected and its halves computed up to t (and
/// bisected again where they fail), until every piece reaches the horizon, the budget
/// (pieces or seconds) is spent, or the failing pieces are too small to cut. Lockstep makes
/// an exhausted budget cost every piece the same steps: `safe_steps` is then the step reached.
/// `tick(step, pieces)` reports progress.
pub fn refine(
    dynamics: &dyn BoxDynamics,
    policy: &PolicySets,
    init: &[Iv],
    prop: &Property,
    settings: &ReachSettings,
    tick: &(dyn Fn(usize, usize) + Sync),
) -> Refined {
    let start = Instant::now();
    let deadline = settings.deadline.unwrap_or(start + std::time::Duration::from_secs_f64(settings.budget_s.max(0.0)));
    let timed_out = || Instant::now() >= deadline;
    // the tubes stop at the deadline inside a step too
    let settings = &ReachSettings { deadline: Some(deadline), ..settings.clone() };
    let mut runs: Vec<(IvBox, TubeRun)> =
        split_box(init, settings.split).into_iter().map(|b| (b.clone(), TubeRun::new(&b))).collect();
    let mut pieces = runs.len();
    let mut done: Vec<Leaf> = Vec::new();
    let mut budget_spent = false;
    for t in 1..=settings.steps {
        if runs.iter().all(|(_, r)| r.finished(settings.steps)) {
            break;
        }
        if timed_out() {
            budget_spent = true;
            runs.iter_mut().filter(|(_, r)| !r.finished(settings.steps)).for_each(|(_, r)| r.out_of_time());
            break;
        }
        runs.par_iter_mut().for_each(|(_, r)| r.step(dynamics, policy, prop, settings));
        let (mut failing, ok): (Vec<_>, Vec<_>) = runs.into_iter().partition(|(_, r)| r.tube.failure.is_some());
        runs = ok;
        while let Some((b, run)) = failing.pop() {
            let small = b.iter().zip(&settings.resolution).all(|(v, r)| v.width() <= SMALLEST_PIECE * r);
            let out_of_budget = pieces + 1 > settings.max_init_boxes || timed_out();
            let no_time = matches!(run.tube.failure, Some((_, Failure::OutOfTime)));
            if small || out_of_budget || no_time {
                budget_spent |= out_of_budget || no_time;
                done.push(Leaf { init: b, tube: run.tube });
                continue;
            }
            pieces += 1;
            let (lo, hi) = bisect(&b, &settings.resolution);
            let halves: Vec<(IvBox, TubeRun)> = [lo, hi]
                .into_par_iter()
                .map(|h| {
                    let mut r = TubeRun::new(&h);
                    while r.t() < t && !r.finished(settings.steps) {
                        if timed_out() {
                            r.out_of_time();
                            break;
                        }
                        r.step(dynamics, policy, prop, settings);
                    }
                    (h, r)
                })
                .collect();
            for h in halves {
                if h.1.tube.failure.is_some() {
                    failing.push(h);
                } else {
                    runs.push(h);
                }
            }
        }
        tick(t, pieces);
    }
    let mut leaves = done;
    leaves.extend(runs.into_iter().map(|(init, r)| Leaf { init, tube: r.tube }));
    Refined { leaves, budget_spent }
}
