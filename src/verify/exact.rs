//! Exact ranges by branch and bound: sound upper bounds from linear bound propagation, lower
//! bounds from concrete witnesses, until the gap is within tolerance. Boxes split on inputs;
//! an extreme that input splitting has not closed within `RELU_SPLIT_AFTER` boxes is then
//! closed box by box by ReLU branch and bound with linear programs (`relu_bab.rs`), in boxes
//! where at most `MAX_UNSTABLE` ReLUs are unstable.

use super::bounds::{objective_upper_within, NetF64, ObjectiveBound, PreBounds};
use super::input_split::SplitRule;
use super::relu_bab::maximize_relu_bab;
use super::{Bounded, InputBox, Range};
use crate::nn::ReluNet;
use std::collections::BinaryHeap;
use std::time::Instant;

/// What a search is after.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Goal {
    /// The maximum within tolerance.
    Maximize,
    /// Only whether the maximum is >= 0: stop at a point >= 0, or once every bound is < 0.
    Decide,
}

/// Tolerances and limits of the exact method.
#[derive(Clone, Copy, Debug)]
pub struct ExactOptions {
    pub abs_tol: f64,
    pub rel_tol: f64,
    /// Boxes to bound before giving up on closing the gap (the result is then sound, not
    /// exact); ReLU branch and bound may solve ten linear programs per box besides.
    pub max_boxes: usize,
    /// Close boxes with at most `MAX_UNSTABLE` unstable ReLUs by ReLU branch and bound (LPs);
    /// off: input splitting only.
    pub relu_split: bool,
    /// How the input splitting of a property's low-dimensional disjuncts splits a box
    /// (`property.rs`, `input_split.rs`).
    pub split_rule: SplitRule,
}

impl Default for ExactOptions {
    fn default() -> Self {
        ExactOptions {
            abs_tol: 1e-6,
            rel_tol: 1e-6,
            max_boxes: 200_000,
            relu_split: true,
            split_rule: SplitRule::LookAhead,
        }
    }
}

/// Outward margin for the rounding of f64 bound arithmetic.
fn margin(v: f64) -> f64 {
    1e-12 * (1.0 + v.abs())
}

/// Boxes bounded (per extreme) before boxes start to be closed by ReLU splitting.
const RELU_SPLIT_AFTER: usize = 256;

/// Most unstable ReLUs of a box handed to ReLU branch and bound.
pub const MAX_UNSTABLE: usize = 48;

/// Linear programs one box's ReLU branch and bound may solve before the box goes back to input
/// splitting (halved after every box it failed to close, until below `MIN_LPS_PER_BOX`); an
/// extreme may solve `LPS_PER_BOX_BUDGET` LPs per box of its `max_boxes` in all.
const MAX_LPS_PER_BOX: usize = 400;
const MIN_LPS_PER_BOX: usize = 16;
const LPS_PER_BOX_BUDGET: usize = 3;

/// Unstable ReLUs of `pre`.
fn count_unstable(net: &NetF64, pre: &PreBounds) -> usize {
    net.layers
        .iter()
        .enumerate()
        .filter(|(_, l)| l.relu)
        .map(|(k, l)| (0..l.n_out).filter(|&i| pre.lo[k][i] < 0.0 && pre.hi[k][i] > 0.0).count())
        .sum()
}

/// A box waiting in the heap (its upper bound is the heap entry's bound).
struct Node {
    bx: InputBox,
    /// The box's bound: its linear part and pre-activation bounds (its halves start from them).
    bound: ObjectiveBound,
    /// Whether few enough ReLUs are unstable for ReLU branch and bound to close the box (tried
    /// when the box comes to the top of the heap).
    lp: bool,
}

/// One maximization in progress: the open boxes, the best point found, the budgets.
struct Search<'a> {
    obj: NetF64,
    opts: &'a ExactOptions,
    best: f64,
    arg: Vec<f64>,
    heap: BinaryHeap<Bounded<Node>>,
    /// The largest bound of a box closed within tolerance.
    pruned_ub: f64,
    boxes: usize,
    /// Linear programs left to ReLU branch and bound (a budget of their own).
    lps_left: usize,
    /// Boxes in a row that ReLU branch and bound failed to close.
    failures: u32,
    goal: Goal,
    deadline: Option<Instant>,
    /// Buffers for evaluating candidate points.
    scratch: (Vec<f64>, Vec<f64>),
}

impl Search<'_> {
    /// A sound upper bound of the objective over `b` (inside a box whose bounds are `outer`).
    fn bound(&self, b: &InputBox, outer: Option<&PreBounds>) -> ObjectiveBound {
        objective_upper_within(&self.obj, b, outer)
    }

    fn try_point(&mut self, x: Vec<f64>) {
        let v = self.obj.eval_first(&x, &mut self.scratch.0, &mut self.scratch.1);
        if v > self.best {
            self.best = v;
            self.arg = x;
        }
    }

    fn tol(&self, best: f64) -> f64 {
        self.opts.abs_tol + self.opts.rel_tol * best.abs()
    }

    /// Whether a box with bound `ub` can be dropped: it cannot beat the best point by more than
    /// the tolerance (maximizing), or it holds no point >= 0 (deciding).
    fn prune(&self, ub: f64) -> bool {
        match self.goal {
            Goal::Maximize => ub - self.best <= self.tol(self.best),
            Goal::Decide => ub + margin(ub) < 0.0,
        }
    }

    /// Whether ReLU branch and bound may take a box of pre-activation bounds `pre`.
    fn few_unstable(&self, pre: &PreBounds) -> bool {
        self.opts.relu_split && count_unstable(&self.obj, pre) <= MAX_UNSTABLE
    }

    /// Bound a new box: try its centre and its bound's maximizing corner, then close it within
    /// tolerance or queue it. `outer`: the bounds of a box that holds it.
    fn add_box(&mut self, bx: InputBox, outer: Option<&PreBounds>) {
        let bound = self.bound(&bx, outer);
        let ub = bound.upper;
        let center = bx.iter().map(|(l, h)| 0.5 * (l + h)).collect::<Vec<f64>>();
        let corner =
            bx.iter().zip(&bound.coef).map(|((l, h), c)| if *c >= 0.0 { *h } else { *l }).collect::<Vec<f64>>();
        self.try_point(center);
        self.try_point(corner);
        if self.prune(ub) {
            self.pruned_ub = self.pruned_ub.max(ub);
        } else {
            let lp = self.few_unstable(&bound.pre);
            self.heap.push(Bounded { bound: ub, node: Node { bx, bound, lp } });
        }
    }

    /// ReLU branch and bound on a box that input splitting has not closed; `None` when it does
    /// not apply (too early, no LP budget, too many unstable ReLUs, an LP failure).
    fn relu_bab(&mut self, ub: f64, node: &mut Node) -> Option<f64> {
        // ReLU splitting pays only where input splitting stalls: easy extremes close within a
        // few boxes without a single LP
        let lp_cap = (MAX_LPS_PER_BOX >> self.failures.min(16)).min(self.lps_left);
        if !std::mem::take(&mut node.lp) || self.boxes < RELU_SPLIT_AFTER || lp_cap < MIN_LPS_PER_BOX {
            return None;
        }
        let (best, opts) = (self.best, *self.opts);
        let tol_max = move |b: f64| opts.abs_tol + opts.rel_tol * b.abs();
        // deciding: a node closes once its bound is below 0 (its LP margin included)
        let tol_decide = |_: f64| -f64::MIN_POSITIVE;
        let (floor, tol): (f64, &dyn Fn(f64) -> f64) = match self.goal {
            Goal::Maximize => (best, &tol_max),
            Goal::Decide => (0.0, &tol_decide),
        };
        let r = maximize_relu_bab(&self.obj, &node.bound.pre, &node.bx, floor, tol, lp_cap, self.deadline)?;
        self.lps_left = self.lps_left.saturating_sub(r.lps);
        self.failures = if r.closed { 0 } else { self.failures + 1 };
        if !r.arg.is_empty() {
            self.try_point(r.arg);
        }
        Some(ub.min(r.upper))
    }

    /// Split `node` in half where the bound's linear part varies most over the box.
    fn split(&mut self, node: Node) {
        let width = |d: usize| node.bx[d].1 - node.bx[d].0;
        let d = (0..node.bx.len())
            .max_by(|&a, &b| {
                let (sa, sb) = (node.bound.coef[a].abs() * width(a), node.bound.coef[b].abs() * width(b));
                sa.total_cmp(&sb).then(width(a).total_cmp(&width(b)))
            })
            .expect("non-empty box");
        let mid = 0.5 * (node.bx[d].0 + node.bx[d].1);
        for half in [(node.bx[d].0, mid), (mid, node.bx[d].1)] {
            self.boxes += 1;
            // the parent's linear bound holds over the half: where its maximum there already
            // prunes, the half needs no bound of its own
            let inherited = node.bound.linear_max_narrowed(&node.bx, d, half);
            if self.prune(inherited) {
                self.pruned_ub = self.pruned_ub.max(inherited);
                continue;
            }
            let mut child = node.bx.clone();
            child[d] = half;
            self.add_box(child, Some(&node.bound.pre));
        }
    }
}

impl<'a> Search<'a> {
    fn start(obj: NetF64, bx: &InputBox, opts: &'a ExactOptions, goal: Goal, deadline: Option<Instant>) -> Self {
        let mut s = Search {
            obj,
            opts,
            best: f64::NEG_INFINITY,
            arg: Vec::new(),
            heap: BinaryHeap::new(),
            pruned_ub: f64::NEG_INFINITY,
            boxes: 1,
            // linear programs have a budget of their own (input splitting still gets all of its
            // boxes), and every box they fail to close halves what the next box may spend: where
            // they close nothing (LunarLander's wide 8-D cubes) they stop soon
            lps_left: LPS_PER_BOX_BUDGET * opts.max_boxes,
            failures: 0,
            goal,
            deadline,
            scratch: (Vec::new(), Vec::new()),
        };
        let bound0 = s.bound(bx, None);
        let ub0 = bound0.upper;
        let center = bx.iter().map(|(l, h)| 0.5 * (l + h)).collect::<Vec<f64>>();
        let corner =
            bx.iter().zip(&bound0.coef).map(|((l, h), c)| if *c >= 0.0 { *h } else { *l }).collect::<Vec<f64>>();
        s.try_point(center);
        s.try_point(corner);
        if s.prune(ub0) && goal == Goal::Decide {
            s.pruned_ub = ub0;
        } else {
            let lp = s.few_unstable(&bound0.pre);
            s.heap.push(Bounded { bound: ub0, node: Node { bx: bx.clone(), bound: bound0, lp } });
        }
        s
    }

    /// Work on the box with the largest bound.
    fn step(&mut self) {
        let Bounded { bound: ub, mut node } = self.heap.pop().expect("an open box");
        match self.relu_bab(ub, &mut node) {
            Some(ub) if self.prune(ub) => self.pruned_ub = self.pruned_ub.max(ub),
            // not closed within its LP budget: back to input splitting
            Some(ub) => self.heap.push(Bounded { bound: ub, node }),
            None => self.split(node),
        }
    }

    fn out_of_time(&self) -> bool {
        self.deadline.is_some_and(|d| Instant::now() >= d)
    }
}

/// The maximum of `c · net(x)` over `bx`: (sound upper bound, best value found, its point, closed within tolerance).
pub fn maximize(net: &ReluNet, c: &[f64], bx: &InputBox, opts: &ExactOptions) -> (f64, f64, Vec<f64>, bool) {
    let mut s = Search::start(NetF64::with_objective(net, c), bx, opts, Goal::Maximize, None);
    while let Some(top) = s.heap.peek() {
        let global = top.bound.max(s.pruned_ub);
        if global - s.best <= s.tol(s.best) {
            return (global + margin(global), s.best, s.arg, true);
        }
        if s.boxes >= opts.max_boxes {
            return (global + margin(global), s.best, s.arg, false);
        }
        s.step();
    }
    let global = s.pruned_ub.max(s.best);
    (global + margin(global), s.best, s.arg, true)
}

/// Whether a single-output network reaches 0 over a box.
#[derive(Clone, Debug, PartialEq)]
pub enum Decision {
    /// A point of the box where the output (in f64) is >= 0, and that value.
    Reached { x: Vec<f64>, value: f64 },
    /// Proved: the output is below `upper` < 0 everywhere in the box.
    Below { upper: f64 },
    /// Neither within the budget (`timed_out`: the deadline passed first); `upper` is the sound
    /// bound reached, `best` the largest value seen.
    Open { upper: f64, best: f64, timed_out: bool },
}

/// Decide whether `obj` (one output) reaches 0 somewhere in `bx`: a witness, a proof that it
/// does not, or neither within `opts.max_boxes` and the deadline.
pub fn decide_nonnegative(obj: NetF64, bx: &InputBox, opts: &ExactOptions, deadline: Option<Instant>) -> Decision {
    assert_eq!(obj.layers.last().map(|l| l.n_out), Some(1), "one output");
    let mut s = Search::start(obj, bx, opts, Goal::Decide, deadline);
    loop {
        if s.best >= 0.0 {
            return Decision::Reached { x: s.arg, value: s.best };
        }
        let open = s.heap.peek().map_or(f64::NEG_INFINITY, |t| t.bound);
        let global = open.max(s.pruned_ub);
        if s.heap.is_empty() {
            return Decision::Below { upper: global + margin(global) };
        }
        let timed_out = s.out_of_time();
        if timed_out || s.boxes >= opts.max_boxes {
            return Decision::Open { upper: global + margin(global), best: s.best, timed_out };
        }
        s.step();
    }
}

/// The exact range of output `j` of `net` over `bx`.
pub fn exact_range(net: &ReluNet, bx: &InputBox, j: usize, opts: &ExactOptions) -> Range {
    let mut c = vec![0.0; net.out_dim()];
    c[j] = 1.0;
    let (hi, _, argmax, ex_hi) = maximize(net, &c, bx, opts);
    c[j] = -1.0;
    let (neg_lo, _, argmin, ex_lo) = maximize(net, &c, bx, opts);
    Range { min: -neg_lo, max: hi, argmin, argmax, exact: ex_hi && ex_lo }
}
