//! Exact verification of a decision-tree policy (VIPER, PIRL) on a box: the leaves some state
//! of the box reaches, hence its exact action set (discrete) or output ranges (continuous).
//!
//! A tree is piecewise affine, so nothing is approximated: the walk narrows the box through
//! every axis guard (`x_i <= t` / `x_i > t`, open and closed ends kept apart, so a state on a
//! threshold goes where the tree sends it), and keeps oblique guards (`w · x <= t`) that cut
//! the box as constraints of a linear program (microlp) decided at the leaf. A leaf is in when
//! a witness state — the narrowed box's centre, or the LP's point of largest slack — reaches
//! it in the tree's own f32 evaluation; out when the LP proves its region empty (beyond the
//! simplex's tolerance); and kept, unshown, in the measure-zero cases between (the cube's
//! result is then sound but not `exact`). Real-valued semantics, as for networks: the box's
//! states are reals, the tree's constants its f32 values.

use super::grid::CubeResult;
use super::{InputBox, Range};
use crate::envs::Space;
use crate::nn::{DecisionTree, Guard, Leaf, Node};
use microlp::{ComparisonOp, OptimizationDirection, Problem};

/// One end of an interval; `open` excludes the value itself.
#[derive(Clone, Copy, Debug)]
struct End {
    v: f64,
    open: bool,
}

/// The region of a path: the box narrowed by its axis guards, and its oblique guards as
/// `(coefficients, threshold, holds)` (`holds`: `w · x <= t`, else `w · x > t`).
#[derive(Clone, Debug)]
struct Region {
    lo: Vec<End>,
    hi: Vec<End>,
    cuts: Vec<(Vec<f64>, f64, bool)>,
}

impl Region {
    fn nonempty(&self, i: usize) -> bool {
        let (l, h) = (self.lo[i], self.hi[i]);
        l.v < h.v || (l.v == h.v && !l.open && !h.open)
    }
    fn centre(&self) -> Vec<f64> {
        self.lo.iter().zip(&self.hi).map(|(l, h)| 0.5 * (l.v + h.v)).collect()
    }
    fn closed_box(&self) -> InputBox {
        self.lo.iter().zip(&self.hi).map(|(l, h)| (l.v, h.v)).collect()
    }
}

/// A reachable leaf: its node, a witness state when one was shown, and the region.
struct Reached {
    leaf: usize,
    witness: Option<Vec<f64>>,
    region: Region,
}

fn dense(g: &Guard, n: usize) -> Vec<f64> {
    let mut w = vec![0.0; n];
    for (i, c) in &g.terms {
        w[*i] += *c as f64;
    }
    w
}

/// Interval of `w · x` over the closed box.
fn interval(w: &[f64], bx: &InputBox) -> (f64, f64) {
    w.iter().zip(bx).fold((0.0, 0.0), |(lo, hi), (c, (l, h))| {
        let (a, b) = (c * l, c * h);
        (lo + a.min(b), hi + a.max(b))
    })
}

/// Outward margin for an LP optimum (the simplex works to ~1e-9).
fn lp_margin(v: f64) -> f64 {
    1e-8 * (1.0 + v.abs())
}

/// Optimize `objective · x` over the region's closed box and cuts; the optimum and its point
/// (`None` where the solver fails: the caller falls back to the box's interval, sound).
fn lp_opt(region: &Region, objective: &[f64], dir: OptimizationDirection) -> Option<(f64, Vec<f64>)> {
    let mut lp = Problem::new(dir);
    let bx = region.closed_box();
    let xs: Vec<_> = bx.iter().zip(objective).map(|((l, h), c)| lp.add_var(*c, (*l, *h))).collect();
    for (w, t, holds) in &region.cuts {
        let terms: Vec<_> = xs.iter().zip(w).filter(|(_, c)| **c != 0.0).map(|(v, c)| (*v, *c)).collect();
        let op = if *holds { ComparisonOp::Le } else { ComparisonOp::Ge };
        lp.add_constraint(terms, op, *t);
    }
    let sol = lp.solve().ok()?;
    Some((sol.objective(), xs.iter().zip(&bx).map(|(v, (l, h))| sol[*v].clamp(*l, *h)).collect()))
}

/// What the LP says of a region with cuts.
enum Inside {
    /// Empty beyond the simplex's tolerance: the leaf is out.
    Empty,
    /// The state of largest slack, and the slack (positive: strictly inside every cut).
    At(f64, Vec<f64>),
    /// The solver failed: the leaf stays in, unshown (sound).
    Unknown,
}

/// The state of largest slack in the region's cuts.
fn most_inside(region: &Region) -> Inside {
    let mut lp = Problem::new(OptimizationDirection::Maximize);
    let bx = region.closed_box();
    let xs: Vec<_> = bx.iter().map(|(l, h)| lp.add_var(0.0, (*l, *h))).collect();
    let slack = lp.add_var(1.0, (f64::NEG_INFINITY, 1.0));
    for (w, t, holds) in &region.cuts {
        let scale = w.iter().map(|c| c.abs()).sum::<f64>().max(1e-30);
        let mut terms: Vec<_> = xs.iter().zip(w).filter(|(_, c)| **c != 0.0).map(|(v, c)| (*v, *c / scale)).collect();
        // holds: w·x/s + slack <= t/s;  else: w·x/s - slack >= t/s
        terms.push((slack, if *holds { 1.0 } else { -1.0 }));
        let op = if *holds { ComparisonOp::Le } else { ComparisonOp::Ge };
        lp.add_constraint(terms, op, *t / scale);
    }
    // the slack is free below, so the LP is feasible: an error is the solver's, not the region's
    let Ok(sol) = lp.solve() else { return Inside::Unknown };
    let s = sol[slack];
    if s < -lp_margin(0.0) * 100.0 {
        return Inside::Empty;
    }
    Inside::At(s, xs.iter().zip(&bx).map(|(v, (l, h))| sol[*v].clamp(*l, *h)).collect())
}

/// Whether the tree's f32 evaluation at `x` reaches `leaf`.
fn reaches(tree: &DecisionTree, x: &[f64], leaf: usize) -> bool {
    let x32: Vec<f32> = x.iter().map(|v| *v as f32).collect();
    tree.leaf_of(&x32) == leaf
}

fn walk(tree: &DecisionTree, k: usize, region: Region, out: &mut Vec<Reached>) {
    match &tree.nodes()[k] {
        Node::Leaf(_) => {
            let witness = if region.cuts.is_empty() {
                Some(region.centre())
            } else {
                match most_inside(&region) {
                    Inside::Empty => return,
                    Inside::At(s, x) => (s > 0.0).then_some(x),
                    Inside::Unknown => None,
                }
            };
            let witness = witness.filter(|x| reaches(tree, x, k));
            out.push(Reached { leaf: k, witness, region });
        }
        Node::Split { guard, then, otherwise } => {
            let t = guard.threshold as f64;
            if let Some(i) = guard.axis_index() {
                let mut yes = region.clone();
                if t < yes.hi[i].v {
                    yes.hi[i] = End { v: t, open: false };
                }
                if yes.nonempty(i) {
                    walk(tree, *then, yes, out);
                }
                let mut no = region;
                if t >= no.lo[i].v {
                    no.lo[i] = End { v: t, open: true };
                }
                if no.nonempty(i) {
                    walk(tree, *otherwise, no, out);
                }
                return;
            }
            let w = dense(guard, tree.in_dim());
            let (lo, hi) = interval(&w, &region.closed_box());
            if lo <= t {
                let mut yes = region.clone();
                if hi > t {
                    yes.cuts.push((w.clone(), t, true));
                }
                walk(tree, *then, yes, out);
            }
            if hi > t {
                let mut no = region;
                if lo <= t {
                    no.cuts.push((w, t, false));
                }
                walk(tree, *otherwise, no, out);
            }
        }
    }
}

/// The reachable leaves of `tree` in `bx`.
fn reachable(tree: &DecisionTree, bx: &InputBox) -> Vec<Reached> {
    let region = Region {
        lo: bx.iter().map(|(l, _)| End { v: *l, open: false }).collect(),
        hi: bx.iter().map(|(_, h)| End { v: *h, open: false }).collect(),
        cuts: Vec::new(),
    };
    let mut out = Vec::new();
    walk(tree, 0, region, &mut out);
    out
}

/// Range of output `o` of an affine leaf over a reached region, with its extreme points.
fn leaf_range(leaf: &Leaf, o: usize, r: &Reached, n: usize) -> Range {
    let Leaf::Affine { bias, terms } = leaf else { unreachable!("continuous trees have affine leaves") };
    let mut w = vec![0.0; n];
    for (i, c) in &terms[o] {
        w[*i] += *c as f64;
    }
    let b = bias[o] as f64;
    let bx = r.region.closed_box();
    if r.region.cuts.is_empty() {
        let pick = |up: bool| -> Vec<f64> {
            w.iter().zip(&bx).map(|(c, (l, h))| if (*c > 0.0) == up { *h } else { *l }).collect()
        };
        let (lo, hi) = interval(&w, &bx);
        return Range { min: b + lo, max: b + hi, argmin: pick(false), argmax: pick(true), exact: r.witness.is_some() };
    }
    let min = lp_opt(&r.region, &w, OptimizationDirection::Minimize);
    let max = lp_opt(&r.region, &w, OptimizationDirection::Maximize);
    match (min, max) {
        (Some((lo, xl)), Some((hi, xh))) => Range {
            min: b + lo - lp_margin(lo),
            max: b + hi + lp_margin(hi),
            argmin: xl,
            argmax: xh,
            exact: r.witness.is_some(),
        },
        // the solver failed on a region shown non-empty: fall back to the box (sound, not exact)
        _ => {
            let (lo, hi) = interval(&w, &bx);
            Range { min: b + lo, max: b + hi, argmin: vec![], argmax: vec![], exact: false }
        }
    }
}

fn leaf(tree: &DecisionTree, k: usize) -> &Leaf {
    match &tree.nodes()[k] {
        Node::Leaf(l) => l,
        Node::Split { .. } => unreachable!("the walk ends at leaves"),
    }
}

/// The smallest range holding both.
fn union(a: Range, b: Range) -> Range {
    let (min, argmin) = if a.min <= b.min { (a.min, a.argmin) } else { (b.min, b.argmin) };
    let (max, argmax) = if a.max >= b.max { (a.max, a.argmax) } else { (b.max, b.argmax) };
    Range { min, max, argmin, argmax, exact: a.exact && b.exact }
}

/// The verification of `tree` on cube `index` (`bx`): the exact action set (discrete; the
/// outputs are one-hot, their ranges follow from the set) or the means' ranges (continuous).
pub fn tree_cube(tree: &DecisionTree, space: &Space, bx: &InputBox, index: usize) -> CubeResult {
    let reached = reachable(tree, bx);
    let shown = reached.iter().all(|r| r.witness.is_some());
    let n_out = tree.out_dim();
    let point = |r: &Reached| r.witness.clone().unwrap_or_else(|| r.region.centre());
    let (ranges, actions) = match space {
        Space::Discrete(_) => {
            let action = |r: &Reached| match leaf(tree, r.leaf) {
                Leaf::Action(a) => *a,
                Leaf::Affine { .. } => unreachable!("discrete trees have action leaves"),
            };
            let mut set: Vec<usize> = reached.iter().map(action).collect();
            set.sort_unstable();
            set.dedup();
            let ranges = (0..n_out)
                .map(|a| {
                    let with = reached.iter().find(|r| action(r) == a);
                    let without = reached.iter().find(|r| action(r) != a);
                    Range {
                        min: if without.is_some() { 0.0 } else { 1.0 },
                        max: if with.is_some() { 1.0 } else { 0.0 },
                        argmin: without.or(with).map(point).unwrap_or_default(),
                        argmax: with.or(without).map(point).unwrap_or_default(),
                        exact: shown,
                    }
                })
                .collect();
            (ranges, set)
        }
        Space::Box(_) => {
            let ranges = (0..n_out)
                .map(|o| {
                    reached
                        .iter()
                        .map(|r| leaf_range(leaf(tree, r.leaf), o, r, tree.in_dim()))
                        .reduce(union)
                        .expect("some leaf is reachable from any non-empty box")
                })
                .collect();
            (ranges, Vec::new())
        }
    };
    let argmax_actions = actions.clone();
    CubeResult { index, bounds: bx.clone(), ranges, actions, argmax_actions, argmax_exact: shown }
}
