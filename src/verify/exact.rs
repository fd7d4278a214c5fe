//! Exact ranges by branch and bound: sound upper bounds from linear bound propagation, lower
//! bounds from concrete witnesses, until the gap is within tolerance. Boxes split on inputs;
//! an extreme that input splitting has not closed within `RELU_SPLIT_AFTER` boxes is then
//! closed box by box by ReLU branch and bound with linear programs (`relu_bab.rs`), in boxes
//! where at most `MAX_UNSTABLE` ReLUs are unstable.

use super::bounds::{backward_upper, pre_bounds, NetF64, PreBounds};
use super::relu_bab::maximize_relu_bab;
use super::{Bounded, InputBox, Range};
use crate::nn::ReluNet;
use std::collections::BinaryHeap;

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
}

impl Default for ExactOptions {
    fn default() -> Self {
        ExactOptions { abs_tol: 1e-6, rel_tol: 1e-6, max_boxes: 200_000, relu_split: true }
    }
}

/// Outward margin for the rounding of f64 bound arithmetic.
fn margin(v: f64) -> f64 {
    1e-12 * (1.0 + v.abs())
}

/// Boxes bounded (per extreme) before boxes start to be closed by ReLU splitting.
const RELU_SPLIT_AFTER: usize = 64;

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
    coef: Vec<f64>,
    /// The box's pre-activation bounds while few enough ReLUs are unstable for ReLU branch and
    /// bound to close it (done when the box comes to the top of the heap).
    pre: Option<PreBounds>,
}

/// The maximum of `c · net(x)` over `bx`: (sound upper bound, best value found, its point, closed within tolerance).
pub fn maximize(net: &ReluNet, c: &[f64], bx: &InputBox, opts: &ExactOptions) -> (f64, f64, Vec<f64>, bool) {
    let obj = NetF64::with_objective(net, c);
    let last = obj.layers.len() - 1;
    let bound = |b: &InputBox| -> (f64, Vec<f64>, PreBounds) {
        let pre = pre_bounds(&obj, b);
        let (ub, coef) = backward_upper(&obj, last, &[1.0], 1, &pre, b);
        (ub[0].min(pre.hi[last][0]), coef, pre)
    };
    let mut best = f64::NEG_INFINITY;
    let mut arg = Vec::new();
    let try_point = |x: Vec<f64>, best: &mut f64, arg: &mut Vec<f64>| {
        let v = obj.eval(&x);
        if v > *best {
            *best = v;
            *arg = x;
        }
    };
    let center = |b: &InputBox| b.iter().map(|(l, h)| 0.5 * (l + h)).collect::<Vec<f64>>();
    let corner = |b: &InputBox, coef: &[f64]| {
        b.iter().zip(coef).map(|((l, h), c)| if *c >= 0.0 { *h } else { *l }).collect::<Vec<f64>>()
    };
    let few_unstable = |pre: PreBounds| (opts.relu_split && count_unstable(&obj, &pre) <= MAX_UNSTABLE).then_some(pre);
    let (ub0, coef0, pre0) = bound(bx);
    try_point(center(bx), &mut best, &mut arg);
    try_point(corner(bx, &coef0), &mut best, &mut arg);
    let tol = |best: f64| opts.abs_tol + opts.rel_tol * best.abs();
    let mut heap = BinaryHeap::new();
    let mut pruned_ub = f64::NEG_INFINITY;
    heap.push(Bounded { bound: ub0, node: Node { bx: bx.clone(), coef: coef0, pre: few_unstable(pre0) } });
    let mut boxes = 1usize;
    // linear programs have a budget of their own (input splitting still gets all of its boxes),
    // and every box they fail to close halves what the next box may spend: where they close
    // nothing (LunarLander's wide 8-D cubes) they stop soon
    let mut lps_left = LPS_PER_BOX_BUDGET * opts.max_boxes;
    let mut failures = 0u32;
    while let Some(top) = heap.peek() {
        let global = top.bound.max(pruned_ub);
        if global - best <= tol(best) {
            return (global + margin(global), best, arg, true);
        }
        if boxes >= opts.max_boxes {
            return (global + margin(global), best, arg, false);
        }
        let Bounded { bound: mut ub, mut node } = heap.pop().expect("peeked");
        // ReLU splitting pays only where input splitting stalls: easy extremes close within a
        // few boxes without a single LP
        let lp_cap = (MAX_LPS_PER_BOX >> failures.min(16)).min(lps_left);
        if let Some(pre) = node.pre.take().filter(|_| boxes >= RELU_SPLIT_AFTER && lp_cap >= MIN_LPS_PER_BOX) {
            if let Some(r) = maximize_relu_bab(&obj, &pre, &node.bx, best, &tol, lp_cap) {
                lps_left = lps_left.saturating_sub(r.lps);
                failures = if r.closed { 0 } else { failures + 1 };
                if !r.arg.is_empty() {
                    try_point(r.arg, &mut best, &mut arg);
                }
                ub = ub.min(r.upper);
                if ub - best <= tol(best) {
                    pruned_ub = pruned_ub.max(ub);
                } else {
                    // not closed within its LP budget: back to input splitting
                    heap.push(Bounded { bound: ub, node });
                }
                continue;
            }
        }
        // split where the bound's linear part varies most over the box
        let d = (0..node.bx.len())
            .max_by(|&a, &b| {
                let sa = node.coef[a].abs() * (node.bx[a].1 - node.bx[a].0);
                let sb = node.coef[b].abs() * (node.bx[b].1 - node.bx[b].0);
                sa.total_cmp(&sb).then((node.bx[a].1 - node.bx[a].0).total_cmp(&(node.bx[b].1 - node.bx[b].0)))
            })
            .expect("non-empty box");
        let mid = 0.5 * (node.bx[d].0 + node.bx[d].1);
        for half in [(node.bx[d].0, mid), (mid, node.bx[d].1)] {
            let mut child = node.bx.clone();
            child[d] = half;
            let (ub, coef, pre) = bound(&child);
            boxes += 1;
            try_point(center(&child), &mut best, &mut arg);
            try_point(corner(&child, &coef), &mut best, &mut arg);
            if ub - best <= tol(best) {
                pruned_ub = pruned_ub.max(ub);
            } else {
                heap.push(Bounded { bound: ub, node: Node { bx: child, coef, pre: few_unstable(pre) } });
            }
        }
    }
    let global = pruned_ub.max(best);
    (global + margin(global), best, arg, true)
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
