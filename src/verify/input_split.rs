//! Input-split branch and bound for one disjunct of a property: is there an input of the box
//! where every output constraint `a_k · y + c_k <= 0` holds?
//!
//! The constraints are folded into the network's last layer (`v_k = a_k · y + c_k`) and every
//! box is bounded by CROWN: the intermediate bounds (each layer's intersected with the box's
//! parent's), then one linear lower bound per `v_k`. A box is closed as soon as one `v_k` is
//! above 0 all over it — no point there satisfies that constraint. Bounding each constraint on
//! its own is tighter than bounding their minimum (`property::objective`'s network), which
//! relaxes the minimum's ReLUs besides.
//!
//! An open box is split in half by a `SplitRule`: on the input along which the lower bound of
//! its most nearly proved constraint varies most (smear), by bounding both halves on every
//! input and keeping the best split (look-ahead), or by the adaptive rule between them. A half
//! its parent's linear bounds already close costs nothing; each bounded half's centre, its
//! bounds' minimizing corners and a few random points are tried as witnesses. The boxes are
//! taken by turns loosest first and nearest to a witness first (`Frontier`), split in batches
//! across the threads, and the results are taken in the batch's order, so the answer and the
//! boxes counted do not depend on how many threads ran (a search that another disjunct's
//! witness stops, `stop`, ends wherever it is).

use super::bounds::{backward_upper, pre_bounds_within, NetF64, PreBounds};
use super::vnnlib::Constraint;
use super::{Bounded, InputBox};
use crate::nn::LayerF64;
use crate::seeds;
use rand::RngExt;
use rayon::prelude::*;
use std::collections::BinaryHeap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Boxes split per batch (each into two): enough to keep the threads busy, few enough that the
/// order stays close to best-first.
const BATCH: usize = 32;

/// How a box is split.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SplitRule {
    /// Look ahead while it finds better splits than smear would, smear while smear's split
    /// does about as well (in most of the last few hundred look-aheads), looking ahead every
    /// `PROBE_EVERY`-th batch to notice when that changes.
    #[default]
    Adaptive,
    /// Bound both halves on every input and keep the best split (`split`).
    LookAhead,
    /// Halve the input along which the most nearly proved constraint's linear bound varies
    /// most (`|coefficient| × width`, ReluVal's "smear"), without bounding the others.
    Smear,
}

/// The adaptive rule's memory: look-aheads weigh `1 - 1/AGREEMENT_WINDOW` less each time
/// another is made.
const AGREEMENT_WINDOW: f64 = 256.0;
/// Smear takes over while at least this share of recent look-aheads agreed with it.
const AGREEMENT_TO_SMEAR: f64 = 0.75;
/// A look-ahead agrees with smear when smear's split gains this share of what the kept split
/// gains over the parent (the sum of the halves' largest lower bounds).
const SMEAR_GAIN_SHARE: f64 = 0.9;
/// While smear rules, every this-many-th batch looks ahead still.
const PROBE_EVERY: usize = 8;

/// The adaptive rule's tally of how often looking ahead agreed with smear.
#[derive(Default)]
struct Agreement {
    agreed: f64,
    weight: f64,
}

impl Agreement {
    fn record(&mut self, agreed: bool) {
        let keep = 1.0 - 1.0 / AGREEMENT_WINDOW;
        self.agreed = self.agreed * keep + if agreed { 1.0 } else { 0.0 };
        self.weight = self.weight * keep + 1.0;
    }

    /// The rule of batch number `batch`.
    fn rule(&self, batch: usize) -> SplitRule {
        let smear_agrees = self.weight >= 16.0 && self.agreed >= AGREEMENT_TO_SMEAR * self.weight;
        if smear_agrees && !batch.is_multiple_of(PROBE_EVERY) {
            SplitRule::Smear
        } else {
            SplitRule::LookAhead
        }
    }
}

impl std::str::FromStr for SplitRule {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "adaptive" => Ok(SplitRule::Adaptive),
            "look-ahead" => Ok(SplitRule::LookAhead),
            "smear" => Ok(SplitRule::Smear),
            other => Err(format!("split rule '{other}': adaptive, look-ahead or smear")),
        }
    }
}

/// How a search ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Search<W> {
    /// A point where every constraint holds, as the caller confirmed it (`confirm`).
    Witness(W),
    /// No point of the box satisfies every constraint.
    Proved,
    /// The box budget or the deadline (`timed_out`) ran out first.
    Open { timed_out: bool },
    /// `stop` was raised (another disjunct found a witness).
    Cancelled,
}

/// The search's effort, for the summary line.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Effort {
    /// Boxes split.
    pub splits: usize,
    /// Boxes bounded (the root and every half tried; `max_boxes` counts these).
    pub bounded: usize,
}

/// The network with the constraints as its outputs: `v_k = a_k · y + c_k`, folded into the
/// last layer when that layer is linear.
pub fn constraint_net(net: &NetF64, cons: &[Constraint]) -> NetF64 {
    let mut layers = net.layers.clone();
    let m = cons.len();
    match layers.pop() {
        Some(last) if !last.relu => {
            let n = last.n_in;
            let mut w = vec![0.0; m * n];
            let mut b = vec![0.0; m];
            for (k, c) in cons.iter().enumerate() {
                b[k] = c.constant;
                for (j, a) in c.coef.iter().enumerate().filter(|(_, a)| **a != 0.0) {
                    b[k] += a * last.b[j];
                    w[k * n..(k + 1) * n].iter_mut().zip(&last.w[j * n..(j + 1) * n]).for_each(|(o, v)| *o += a * v);
                }
            }
            layers.push(LayerF64 { n_in: n, n_out: m, w, b, relu: false });
        }
        last => {
            let n = last.as_ref().map_or(0, |l| l.n_out);
            layers.extend(last);
            let w = cons.iter().flat_map(|c| c.coef.iter().copied()).collect();
            layers.push(LayerF64 { n_in: n, n_out: m, w, b: cons.iter().map(|c| c.constant).collect(), relu: false });
        }
    }
    NetF64 { layers }
}

/// Outward margin for the rounding of f64 bound arithmetic.
fn margin(v: f64) -> f64 {
    1e-12 * (1.0 + v.abs())
}

/// A box and its bounds: per constraint, the lower bound (`lb`), the linear lower bound's input
/// coefficients (`coef`, `m × n`) and its minimum over the box (`lin_min`).
struct Node {
    bx: InputBox,
    lb: Vec<f64>,
    coef: Vec<f64>,
    lin_min: Vec<f64>,
    pre: PreBounds,
    /// The smallest `max_k v_k` at the points tried (`candidates`): <= 0 at a witness; the
    /// boxes nearest to one are split first.
    nearest: f64,
}

impl Node {
    /// The largest lower bound: > 0 closes the box; the smaller, the nearer the box is to
    /// holding a witness.
    fn key(&self) -> f64 {
        self.lb.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }

    fn closed(&self) -> bool {
        let k = self.key();
        k - margin(k) > 0.0
    }

    /// Whether the linear lower bounds, with input `d` narrowed to `(lo, hi)`, close the box.
    fn closes_narrowed(&self, d: usize, (lo, hi): (f64, f64)) -> bool {
        let n = self.bx.len();
        self.lin_min.iter().enumerate().any(|(k, min)| {
            let c = self.coef[k * n + d];
            let corner = |(l, h): (f64, f64)| if c >= 0.0 { c * l } else { c * h };
            let v = min - corner(self.bx[d]) + corner((lo, hi));
            v - margin(v) > 0.0
        })
    }

    /// The input to split: where the most nearly proved constraint's lower bound varies most
    /// (`|coefficient| × width`), among the inputs whose width relative to the root box's
    /// (`root_width`) is within `MAX_SPLIT_IMBALANCE` of the relatively widest: a lower bound
    /// whose relaxation, not the input, holds it down has coefficients near 0 on the inputs it
    /// depends on, and would otherwise halve the others forever.
    fn split_dim(&self, root_width: &[f64]) -> usize {
        let n = self.bx.len();
        let r = (0..self.lb.len()).max_by(|&a, &b| self.lb[a].total_cmp(&self.lb[b])).unwrap_or(0);
        let width = |d: usize| self.bx[d].1 - self.bx[d].0;
        let rel = |d: usize| if root_width[d] > 0.0 { width(d) / root_width[d] } else { 0.0 };
        let widest = (0..n).map(rel).fold(0.0, f64::max);
        (0..n)
            .filter(|&d| rel(d) * MAX_SPLIT_IMBALANCE >= widest)
            .max_by(|&a, &b| {
                // no constraint (any point is a witness): the relatively widest input
                let smear = |d: usize| if self.lb.is_empty() { 0.0 } else { self.coef[r * n + d].abs() * width(d) };
                smear(a).total_cmp(&smear(b)).then(rel(a).total_cmp(&rel(b)))
            })
            .expect("a non-empty box")
    }
}

/// How much narrower (relative to the root box) the input split may be than the relatively
/// widest one: 2^7, seven more halvings.
const MAX_SPLIT_IMBALANCE: f64 = 128.0;

/// Bound `bx` (inside a box whose bounds are `outer`).
fn bound(spec: &NetF64, bx: InputBox, outer: Option<&PreBounds>) -> Node {
    let mut pre = pre_bounds_within(spec, &bx, outer);
    let last = spec.layers.len() - 1;
    let m = spec.layers[last].n_out;
    // upper bounds of -v_k: their negations are v_k's lower bounds
    let mut lam = vec![0.0; m * m];
    (0..m).for_each(|k| lam[k * m + k] = -1.0);
    let (ub, up_coef) = backward_upper(spec, last, &lam, m, &pre, &bx);
    let lin_min: Vec<f64> = ub.iter().map(|u| -u).collect();
    let coef: Vec<f64> = up_coef.iter().map(|c| -c).collect();
    let lb: Vec<f64> = lin_min.iter().zip(&pre.lo[last]).map(|(a, b)| a.max(*b)).collect();
    // the halves start from these bounds
    pre.lo[last].copy_from_slice(&lb);
    Node { bx, lb, coef, lin_min, pre, nearest: f64::INFINITY }
}

/// Random points tried in every box besides its centre and corners: the open boxes hold all
/// the witnesses there are, so sampling them grows denser as the search closes the rest.
const RANDOM_POINTS: usize = 4;

/// The points of `node` tried as witnesses: its centre, each linear lower bound's minimizer,
/// and `RANDOM_POINTS` uniform points (drawn from a stream named by the box's bounds, so the
/// same box always gets the same points).
fn candidates(node: &Node) -> impl Iterator<Item = Vec<f64>> + '_ {
    let n = node.bx.len();
    let centre = node.bx.iter().map(|(l, h)| 0.5 * (l + h)).collect();
    let corners = (0..node.lb.len()).map(move |k| {
        node.bx.iter().zip(&node.coef[k * n..(k + 1) * n]).map(|((l, h), c)| if *c >= 0.0 { *l } else { *h }).collect()
    });
    let name = node.bx.iter().fold(0u64, |h, (l, u)| seeds::mix(seeds::mix(h, l.to_bits()), u.to_bits()));
    let mut rng = seeds::stream(name, seeds::FALSIFY);
    let random = (0..RANDOM_POINTS)
        .map(move |_| node.bx.iter().map(|(l, h)| l + (h - l) * rng.random::<f64>()).collect::<Vec<f64>>());
    std::iter::once(centre).chain(corners).chain(random)
}

/// A split's outcome: the boxes bounded, the halves kept (`None`: a point, not split), and
/// whether smear would have done about as well (`split`).
type Split<W> = (usize, Option<Vec<Half<W>>>, Option<bool>);

/// What became of one half.
enum Half<W> {
    Closed,
    Open(Node),
    Witness(W),
}

/// Bound a box; a witness among its candidates that `confirm` accepts ends the search.
fn examine<W>(
    spec: &NetF64,
    bx: InputBox,
    outer: Option<&PreBounds>,
    confirm: &(impl Fn(&[f64]) -> Option<W> + Sync),
) -> Half<W> {
    let mut node = bound(spec, bx, outer);
    if node.closed() {
        return Half::Closed;
    }
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let mut nearest = f64::INFINITY;
    for x in candidates(&node) {
        spec.eval_into(&x, &mut a, &mut b);
        let worst = a.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        nearest = nearest.min(worst);
        if worst <= 0.0 {
            if let Some(w) = confirm(&x) {
                return Half::Witness(w);
            }
        }
    }
    node.nearest = nearest;
    Half::Open(node)
}

/// Split `node` in two, looking ahead: on every input within `MAX_SPLIT_IMBALANCE` of the
/// relatively widest, both halves are bounded (a half its parent's linear bounds already close
/// costs nothing), and the split kept is the one whose halves' largest lower bounds are best in
/// sum (a closed half counts 0, the most a half can count). Where no split improves on the
/// parent, the one `split_dim` names is kept. Returns the boxes bounded, the halves kept
/// (`None`: the box is a point and cannot be split) and, looking ahead among several inputs,
/// whether smear's split (the one `split_dim` names) would have done about as well.
///
/// `SplitRule::Smear` tries the one input `split_dim` names instead; the rules are measured side
/// by side on ACAS Xu by `benches/vnncomp/split_rules.py` (`benches/results/split_rules.json`).
fn split<W>(
    spec: &NetF64,
    rule: SplitRule,
    root_width: &[f64],
    node: &Node,
    confirm: &(impl Fn(&[f64]) -> Option<W> + Sync),
) -> Split<W> {
    let n = node.bx.len();
    let rel = |d: usize| if root_width[d] > 0.0 { (node.bx[d].1 - node.bx[d].0) / root_width[d] } else { 0.0 };
    let widest = (0..n).map(rel).fold(0.0, f64::max);
    let mut bounded = 0;
    let mut tried: Vec<(usize, f64, Vec<Half<W>>)> = Vec::with_capacity(n);
    let smear = (rule == SplitRule::Smear && widest > 0.0).then(|| node.split_dim(root_width));
    let inputs = (0..n).filter(|&d| rel(d) > 0.0 && rel(d) * MAX_SPLIT_IMBALANCE >= widest);
    for d in inputs.filter(|d| smear.is_none_or(|s| s == *d)) {
        let (lo, hi) = node.bx[d];
        let mid = 0.5 * (lo + hi);
        let mut score = 0.0;
        let mut halves = Vec::with_capacity(2);
        for half in [(lo, mid), (mid, hi)] {
            if node.closes_narrowed(d, half) {
                halves.push(Half::Closed);
                continue;
            }
            bounded += 1;
            let mut bx = node.bx.clone();
            bx[d] = half;
            let h = examine(spec, bx, Some(&node.pre), confirm);
            match &h {
                Half::Witness(_) => return (bounded, Some(vec![h]), None),
                Half::Open(child) => score += child.key().min(0.0),
                Half::Closed => {}
            }
            halves.push(h);
        }
        tried.push((d, score, halves));
    }
    if tried.is_empty() {
        // a point (every input of width 0) left open: a witness there did not hold in float32
        return (bounded, None, None);
    }
    let parent = 2.0 * node.key();
    let best = tried.iter().enumerate().max_by(|a, b| a.1 .1.total_cmp(&b.1 .1)).map(|(i, t)| (i, t.1));
    let named = || {
        let d = node.split_dim(root_width);
        tried.iter().position(|t| t.0 == d).expect("split_dim picks among the inputs tried")
    };
    let keep = match best {
        Some((i, score)) if score > parent + 1e-9 * (1.0 + parent.abs()) => i,
        _ => named(),
    };
    // smear would have done as well: its split gains at least SMEAR_GAIN_SHARE of the kept one's
    let agreed = (tried.len() > 1).then(|| {
        let smear = tried[named()].1 - parent;
        let kept = tried[keep].1 - parent;
        smear >= SMEAR_GAIN_SHARE * kept
    });
    (bounded, Some(tried.swap_remove(keep).2), agreed)
}

/// The open boxes, taken in two orders by turns: the loosest first (the smallest largest lower
/// bound: what a proof must refine anyway) and the nearest to a witness first (`nearest`). A
/// box sits in both heaps and is taken once; the other heap's entry is skipped when it comes up.
struct Frontier {
    boxes: Vec<Option<Node>>,
    free: Vec<usize>,
    loosest: BinaryHeap<Bounded<usize>>,
    nearest: BinaryHeap<Bounded<usize>>,
    open: usize,
}

impl Frontier {
    fn new() -> Self {
        Frontier {
            boxes: Vec::new(),
            free: Vec::new(),
            loosest: BinaryHeap::new(),
            nearest: BinaryHeap::new(),
            open: 0,
        }
    }

    fn push(&mut self, node: Node) {
        let (loose, near) = (-node.key(), -node.nearest);
        let id = match self.free.pop() {
            Some(id) => {
                self.boxes[id] = Some(node);
                id
            }
            None => {
                self.boxes.push(Some(node));
                self.boxes.len() - 1
            }
        };
        self.loosest.push(Bounded { bound: loose, node: id });
        self.nearest.push(Bounded { bound: near, node: id });
        self.open += 1;
    }

    /// The next box in the order of `heap` (`true`: nearest first).
    fn pop(&mut self, nearest_first: bool) -> Option<Node> {
        loop {
            let heap = if nearest_first { &mut self.nearest } else { &mut self.loosest };
            let id = heap.pop()?.node;
            if let Some(node) = self.boxes[id].take() {
                self.free.push(id);
                self.open -= 1;
                return Some(node);
            }
        }
    }
}

/// Decide whether some point of `bx` satisfies every constraint of `cons` on `net`, by
/// `max_boxes` boxes and `deadline`. A point where all hold in f64 is handed to `confirm`
/// (the float32 check); the first it accepts is the witness.
#[allow(clippy::too_many_arguments)]
pub fn decide_conjunction<W: Send>(
    net: &NetF64,
    cons: &[Constraint],
    bx: &InputBox,
    rule: SplitRule,
    max_boxes: usize,
    deadline: Option<Instant>,
    stop: &AtomicBool,
    confirm: impl Fn(&[f64]) -> Option<W> + Sync,
) -> (Search<W>, Effort) {
    let spec = constraint_net(net, cons);
    let mut effort = Effort { splits: 0, bounded: 1 };
    let mut frontier = Frontier::new();
    match examine(&spec, bx.clone(), None, &confirm) {
        Half::Closed => return (Search::Proved, effort),
        Half::Witness(w) => return (Search::Witness(w), effort),
        Half::Open(node) => frontier.push(node),
    }
    let root_width: Vec<f64> = bx.iter().map(|(l, h)| h - l).collect();
    let mut batch = Vec::with_capacity(BATCH);
    let mut agreement = Agreement::default();
    let mut batches = 0;
    while frontier.open > 0 {
        if stop.load(Ordering::Relaxed) {
            return (Search::Cancelled, effort);
        }
        if deadline.is_some_and(|t| Instant::now() >= t) {
            return (Search::Open { timed_out: true }, effort);
        }
        if effort.bounded >= max_boxes {
            return (Search::Open { timed_out: false }, effort);
        }
        batch.clear();
        while batch.len() < BATCH {
            match frontier.pop(batch.len() % 2 == 1) {
                Some(node) => batch.push(node),
                None => break,
            }
        }
        let this = if rule == SplitRule::Adaptive { agreement.rule(batches) } else { rule };
        batches += 1;
        let results: Vec<Split<W>> =
            batch.par_iter().map(|node| split(&spec, this, &root_width, node, &confirm)).collect();
        for (bounded, halves, agreed) in results {
            effort.splits += 1;
            effort.bounded += bounded;
            if let Some(a) = agreed {
                agreement.record(a);
            }
            let Some(halves) = halves else {
                return (Search::Open { timed_out: false }, effort);
            };
            for half in halves {
                match half {
                    Half::Closed => {}
                    Half::Witness(w) => return (Search::Witness(w), effort),
                    Half::Open(node) => frontier.push(node),
                }
            }
        }
    }
    (Search::Proved, effort)
}
