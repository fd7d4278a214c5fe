//! The reachable tube of one initial box: step by step, every box's observations through the
//! policy's action sets and every action through the env's step over boxes; boxes of one
//! resolution cell merged, boxes whose action is ambiguous bisected first.

use super::policy_sets::PolicySets;
use super::{Property, ReachSettings};
use crate::envs::box_dynamics::{ActionSet, BoxDynamics, Termination};
use crate::interval::{box_hull, box_within, Iv, IvBox};
use rayon::prelude::*;
use std::collections::HashMap;
use std::time::Instant;

/// Why a tube stopped short of a proof.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Failure {
    /// A box of step `t` is not inside the safe set.
    LeavesSafe,
    /// A box ends its episode (the env terminates) outside the goal, or the horizon ended
    /// before every box reached the goal.
    MissesGoal,
    /// The refinement's time budget ran out before the horizon.
    OutOfTime,
}

impl Failure {
    pub fn describe(self) -> &'static str {
        match self {
            Failure::LeavesSafe => "a reachable box leaves the safe set",
            Failure::MissesGoal => "a reachable box is not inside the goal (or ends its episode outside it)",
            Failure::OutOfTime => "the time budget ran out (--budget)",
        }
    }
}

/// The tube of one initial box.
#[derive(Clone, Debug)]
pub struct Tube {
    /// Boxes per step (`steps[0]` the initial box), coarsened to the report's size; up to and
    /// including a failing step.
    pub steps: Vec<Vec<IvBox>>,
    /// `Some((t, why))`: the property could not be shown at step `t`.
    pub failure: Option<(usize, Failure)>,
    /// The step by which every box was inside the goal (goal properties).
    pub goal_reached_by: Option<usize>,
    /// Boxes stepped in all (the work done).
    pub box_steps: u64,
    /// The most boxes one step held.
    pub peak_boxes: usize,
}

impl Tube {
    /// Steps shown to satisfy the safety part of the property.
    pub fn safe_steps(&self, horizon: usize) -> usize {
        match self.failure {
            Some((t, Failure::LeavesSafe | Failure::OutOfTime)) => t - 1,
            _ => horizon,
        }
    }
}

/// A tube being computed, one step at a time.
#[derive(Clone, Debug)]
pub struct TubeRun {
    /// The boxes of the last step computed.
    cur: Vec<IvBox>,
    pub tube: Tube,
}

impl TubeRun {
    /// A tube at step 0: the initial box.
    pub fn new(init: &[Iv]) -> Self {
        let cur = vec![init.to_vec()];
        let tube = Tube { steps: vec![cur.clone()], failure: None, goal_reached_by: None, box_steps: 0, peak_boxes: 1 };
        TubeRun { cur, tube }
    }

    /// Steps computed so far.
    pub fn t(&self) -> usize {
        self.tube.steps.len() - 1
    }

    /// Whether the tube has ended: failed, every branch in the goal (or ended), or at the horizon.
    pub fn finished(&self, horizon: usize) -> bool {
        self.tube.failure.is_some() || self.cur.is_empty() || self.t() >= horizon
    }

    /// Compute the next step (nothing once finished).
    pub fn step(&mut self, dynamics: &dyn BoxDynamics, policy: &PolicySets, prop: &Property, settings: &ReachSettings) {
        if self.finished(settings.steps) {
            return;
        }
        let t = self.t() + 1;
        // the flow between steps t - 1 and t is checked where the safe set applies at both ends
        let safe_between = prop.safe_at(t - 1);
        let Some(images) = advance(dynamics, policy, &self.cur, safe_between.is_some(), settings) else {
            // the deadline passed during the step
            self.out_of_time();
            return;
        };
        let out = &mut self.tube;
        out.box_steps += self.cur.len() as u64;
        let mut next = Vec::with_capacity(images.len());
        let mut failure = None;
        for (img, between) in images {
            let leaves_between = between.zip(safe_between).is_some_and(|(b, s)| !box_within(&b, s));
            if leaves_between || prop.safe_at(t).is_some_and(|s| !box_within(&img, s)) {
                // kept in the report: where the tube left the safe set
                failure = Some(Failure::LeavesSafe);
                next.push(img);
                continue;
            }
            if prop.goal.as_ref().is_some_and(|g| box_within(&img, g)) {
                continue;
            }
            match dynamics.continuing(&img) {
                Some(c) if dynamics.termination(&img) != Termination::Always => next.push(c),
                // every state of the box ends its episode here
                _ if prop.goal.is_some() => {
                    failure = failure.or(Some(Failure::MissesGoal));
                    next.push(img);
                }
                _ => {}
            }
        }
        if failure.is_none() && t == settings.steps && prop.goal.is_some() && !next.is_empty() {
            failure = Some(Failure::MissesGoal);
        }
        let merged = merge(next, &settings.resolution, settings.max_boxes);
        out.peak_boxes = out.peak_boxes.max(merged.len());
        out.steps.push(coarsen(&merged, settings.report_boxes));
        if let Some(why) = failure {
            out.failure = Some((t, why));
        } else if merged.is_empty() && prop.goal.is_some() {
            out.goal_reached_by = Some(t);
        }
        self.cur = merged;
    }

    /// Mark the tube as stopped by the time budget at its next step.
    pub fn out_of_time(&mut self) {
        let t = self.t() + 1;
        self.tube.failure = Some((t, Failure::OutOfTime));
    }
}

/// The tube from `init` for `settings.steps` steps (or until the property fails or the
/// deadline passes).
pub fn tube(
    dynamics: &dyn BoxDynamics,
    policy: &PolicySets,
    init: &[Iv],
    prop: &Property,
    settings: &ReachSettings,
) -> Tube {
    let mut run = TubeRun::new(init);
    while !run.finished(settings.steps) {
        if settings.deadline.is_some_and(|d| Instant::now() >= d) {
            run.out_of_time();
            break;
        }
        run.step(dynamics, policy, prop, settings);
    }
    run.tube
}

/// The images of every box of `boxes` under one closed-loop step, each with the box of the
/// states the env passes through on the way when `between` asks for it (and the env has one);
/// `None` when `settings.deadline` passes before every box is stepped.
fn advance(
    dynamics: &dyn BoxDynamics,
    policy: &PolicySets,
    boxes: &[IvBox],
    between: bool,
    settings: &ReachSettings,
) -> Option<Vec<(IvBox, Option<IvBox>)>> {
    let per_box: Option<Vec<Vec<(IvBox, Option<IvBox>)>>> = boxes
        .par_iter()
        .map(|b| {
            if settings.deadline.is_some_and(|d| Instant::now() >= d) {
                return None;
            }
            let mut pieces = Vec::new();
            for wide in split_wide(b.clone(), &settings.resolution, MAX_PIECES) {
                with_actions(dynamics, policy, wide, settings.refine_depth, &settings.resolution, &mut pieces);
            }
            let images = pieces.into_iter().flat_map(|(piece, actions)| {
                let flow = |a: &ActionSet| if between { dynamics.between(&piece, a) } else { None };
                actions.iter().map(|a| (dynamics.step(&piece, a), flow(a))).collect::<Vec<_>>()
            });
            Some(images.collect())
        })
        .collect();
    Some(per_box?.into_iter().flatten().collect())
}

/// Most pieces one box is cut into for being wider than twice the resolution.
const MAX_PIECES: usize = 4;

/// `b` bisected until no dimension is wider than twice `resolution` (at most `max` pieces).
fn split_wide(b: IvBox, resolution: &[f64], max: usize) -> Vec<IvBox> {
    let mut out = vec![b];
    while out.len() < max {
        let Some(k) = out.iter().position(|b| b.iter().zip(resolution).any(|(v, r)| v.width() > 2.0 * r)) else {
            break;
        };
        let (lo, hi) = bisect(&out[k], resolution);
        out[k] = lo;
        out.push(hi);
    }
    out
}

/// `b` with its action sets, bisected (up to `depth` times) where the policy may take more
/// than one action, so that fewer states are stepped with an action they do not take.
pub fn with_actions(
    dynamics: &dyn BoxDynamics,
    policy: &PolicySets,
    b: IvBox,
    depth: usize,
    resolution: &[f64],
    out: &mut Vec<(IvBox, Vec<ActionSet>)>,
) {
    let obs = dynamics.observe(&b);
    let actions = policy.actions(&obs, false);
    let ambiguous = actions.len() > 1 || matches!(actions.first(), Some(ActionSet::Continuous(_)));
    if !ambiguous {
        out.push((b, actions));
        return;
    }
    if depth == 0 {
        // the last piece: discrete actions the bounds leave open, the exact method decides
        let actions = if actions.len() > 1 { policy.actions(&obs, true) } else { actions };
        out.push((b, actions));
        return;
    }
    let (lo, hi) = bisect(&b, resolution);
    with_actions(dynamics, policy, lo, depth - 1, resolution, out);
    with_actions(dynamics, policy, hi, depth - 1, resolution, out);
}

/// The two halves of `b` across its widest dimension relative to `scale`.
pub fn bisect(b: &[Iv], scale: &[f64]) -> (IvBox, IvBox) {
    let d =
        (0..b.len()).max_by(|i, j| (b[*i].width() / scale[*i]).total_cmp(&(b[*j].width() / scale[*j]))).expect("a dim");
    let m = b[d].mid();
    let (mut lo, mut hi) = (b.to_vec(), b.to_vec());
    lo[d] = Iv::new(b[d].lo, m);
    hi[d] = Iv::new(m, b[d].hi);
    (lo, hi)
}

/// Boxes whose centres share a cell of `resolution` merged into their hull; the cells doubled
/// until at most `max_boxes` remain.
pub fn merge(boxes: Vec<IvBox>, resolution: &[f64], max_boxes: usize) -> Vec<IvBox> {
    let mut res = resolution.to_vec();
    let mut boxes = boxes;
    loop {
        let mut cells: HashMap<Vec<i64>, IvBox> = HashMap::with_capacity(boxes.len());
        for b in boxes {
            let key: Vec<i64> = b.iter().zip(&res).map(|(v, r)| (v.mid() / r).floor() as i64).collect();
            cells.entry(key).and_modify(|h| *h = box_hull(h, &b)).or_insert(b);
        }
        let mut merged: Vec<(Vec<i64>, IvBox)> = cells.into_iter().collect();
        if merged.len() <= max_boxes.max(1) {
            // a fixed order, whatever the hash: results do not depend on it
            merged.sort_by(|a, b| a.0.cmp(&b.0));
            return merged.into_iter().map(|(_, b)| b).collect();
        }
        boxes = merged.into_iter().map(|(_, b)| b).collect();
        for r in &mut res {
            *r *= 2.0;
        }
    }
}

/// At most `limit` boxes covering `boxes` (hulls of neighbours), for reports and plots.
pub fn coarsen(boxes: &[IvBox], limit: usize) -> Vec<IvBox> {
    if boxes.len() <= limit {
        return boxes.to_vec();
    }
    let dims = boxes[0].len();
    let mut hull = boxes[0].clone();
    for b in &boxes[1..] {
        hull = box_hull(&hull, b);
    }
    let res: Vec<f64> = (0..dims).map(|d| (hull[d].width() / 4.0).max(f64::MIN_POSITIVE)).collect();
    merge(boxes.to_vec(), &res, limit)
}
