//! Best-first refinement of the initial box: every piece gets its tube; the piece whose tube
//! failed earliest is bisected and both halves computed again, until every piece is proved,
//! the budget (pieces or seconds) is spent, or the failing pieces are too small to cut.

use super::dynamics::BoxDynamics;
use super::interval::{box_hull, Iv, IvBox};
use super::policy_sets::PolicySets;
use super::tube::{bisect, coarsen, tube, Failure, Tube};
use super::{Property, ReachSettings};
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
                let all: Vec<IvBox> = self.leaves.iter().filter_map(|l| l.tube.steps.get(t)).flatten().cloned().collect();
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

/// Refine best-first from `init`; `tick(pieces done, pieces failing)` reports progress.
pub fn refine(
    dynamics: &dyn BoxDynamics,
    policy: &PolicySets,
    init: &[Iv],
    prop: &Property,
    settings: &ReachSettings,
    tick: &(dyn Fn(usize, usize) + Sync),
) -> Refined {
    let start = Instant::now();
    let mut timed = settings.clone();
    timed.deadline = Some(settings.deadline.unwrap_or(start + std::time::Duration::from_secs_f64(settings.budget_s.max(0.0))));
    let settings = &timed;
    let mut pending = split_box(init, settings.split);
    let mut pieces = pending.len();
    let (mut leaves, mut failing): (Vec<Leaf>, Vec<Leaf>) = (Vec::new(), Vec::new());
    let mut budget_spent = false;
    loop {
        let computed: Vec<Leaf> = pending
            .par_iter()
            .map(|b| Leaf { init: b.clone(), tube: tube(dynamics, policy, b, prop, settings) })
            .collect();
        for leaf in computed {
            if leaf.tube.failure.is_some() {
                failing.push(leaf);
            } else {
                leaves.push(leaf);
            }
        }
        tick(leaves.len(), failing.len());
        // earliest failure last, to pop first
        failing.sort_by_key(|l| std::cmp::Reverse(l.tube.failure.map_or(usize::MAX, |f| f.0)));
        pending = Vec::new();
        let batch = rayon::current_num_threads().max(1);
        while pending.len() < 2 * batch {
            let Some(leaf) = failing.pop() else { break };
            // a piece out of time is not cut: its halves would be out of time too
            if matches!(leaf.tube.failure, Some((_, Failure::OutOfTime))) {
                budget_spent = true;
                leaves.push(leaf);
                continue;
            }
            let small = leaf.init.iter().zip(&settings.resolution).all(|(v, r)| v.width() <= SMALLEST_PIECE * r);
            let out_of_budget =
                pieces + 1 > settings.max_init_boxes || start.elapsed().as_secs_f64() > settings.budget_s;
            if small || out_of_budget {
                budget_spent |= out_of_budget;
                leaves.push(leaf);
                continue;
            }
            let (a, b) = bisect(&leaf.init, &settings.resolution);
            pending.push(a);
            pending.push(b);
            pieces += 1;
        }
        if pending.is_empty() {
            leaves.append(&mut failing);
            break;
        }
    }
    Refined { leaves, budget_spent }
}

/// The smallest box holding every box of `boxes`.
pub fn hull_of(boxes: &[IvBox]) -> Option<IvBox> {
    let first = boxes.first()?.clone();
    Some(boxes[1..].iter().fold(first, |h, b| box_hull(&h, b)))
}
