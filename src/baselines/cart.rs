//! CART (Breiman et al. 1984) as VIPER fits it: a binary tree of `x_i <= t` guards grown
//! greedily to a depth, Gini impurity for action labels (classification) and the summed
//! squared error of every action dimension for means (regression: one tree for the whole
//! action vector, its leaves the mean action). Written here rather than taken from
//! linfa-trees (classification only, over ndarray) or smartcore: it is ~250 lines, sorts once
//! (each split partitions the root's sorted orders stably instead of sorting every node), fits
//! multi-output regression, and picks thresholds a reader can read — the shortest decimal in
//! the middle half of the gap between the two states it separates (CART's midpoint when no
//! short one fits), so that an exported tree says `theta <= 0.05`, not `theta <= 0.0498213`.

use crate::nn::{DecisionTree, Guard, Leaf, Node};

/// What the leaves imitate.
pub enum Targets<'a> {
    /// One action label per state, of `n` actions.
    Classes { labels: &'a [usize], n: usize },
    /// `dim` action values per state.
    Values { values: &'a [f32], dim: usize },
}

/// How far the tree grows.
#[derive(Clone, Copy, Debug)]
pub struct CartOptions {
    /// Guards on the longest path (0: one leaf).
    pub max_depth: usize,
    /// States each leaf keeps at least.
    pub min_samples_leaf: usize,
}

/// A tree before it is laid out as nodes.
enum Built {
    Leaf(Leaf),
    Split { guard: Guard, then: Box<Built>, otherwise: Box<Built> },
}

struct Data<'a> {
    states: &'a [f32],
    dim: usize,
    targets: &'a Targets<'a>,
}

impl Data<'_> {
    fn x(&self, k: usize, f: usize) -> f32 {
        self.states[k * self.dim + f]
    }
    fn width(&self) -> usize {
        match self.targets {
            Targets::Classes { n, .. } => *n,
            Targets::Values { dim, .. } => *dim,
        }
    }
    /// Add state `k`'s target to running sums (class counts, or value sums and squares).
    fn add(&self, k: usize, sums: &mut [f64], sign: f64) {
        match self.targets {
            Targets::Classes { labels, .. } => sums[labels[k]] += sign,
            Targets::Values { values, dim } => {
                for d in 0..*dim {
                    sums[d] += sign * values[k * dim + d] as f64;
                }
            }
        }
    }
    /// The part of the impurity that a split maximises: Σ c²/n (Gini) or Σ S²/n (squared error).
    fn score(sums: &[f64], n: f64) -> f64 {
        sums.iter().map(|s| s * s).sum::<f64>() / n
    }
    fn leaf(&self, idx: &[usize]) -> Leaf {
        let mut sums = vec![0.0; self.width()];
        for k in idx {
            self.add(*k, &mut sums, 1.0);
        }
        match self.targets {
            Targets::Classes { .. } => {
                // the most frequent action, the smallest index on ties
                let best = (0..sums.len()).fold(0, |b, a| if sums[a] > sums[b] { a } else { b });
                Leaf::Action(best)
            }
            Targets::Values { dim, .. } => Leaf::Affine {
                bias: sums.iter().map(|s| (s / idx.len() as f64) as f32).collect(),
                terms: vec![Vec::new(); *dim],
            },
        }
    }
    fn pure(&self, idx: &[usize]) -> bool {
        match self.targets {
            Targets::Classes { labels, .. } => idx.iter().all(|k| labels[*k] == labels[idx[0]]),
            Targets::Values { values, dim } => {
                idx.iter().all(|k| values[k * dim..(k + 1) * dim] == values[idx[0] * dim..(idx[0] + 1) * dim])
            }
        }
    }
}

/// A threshold `t` with `a <= t < b`: the shortest decimal in the gap's middle half, else its midpoint.
pub fn threshold_between(a: f32, b: f32) -> f32 {
    let (a64, b64) = (a as f64, b as f64);
    let (lo, hi) = (a64 + 0.25 * (b64 - a64), b64 - 0.25 * (b64 - a64));
    for digits in 0..=8 {
        let scale = 10f64.powi(digits);
        let t = ((lo * scale).ceil() / scale) as f32;
        if (t as f64) <= hi && a <= t && t < b {
            return t;
        }
    }
    let mid = a + (b - a) / 2.0;
    if a <= mid && mid < b {
        mid
    } else {
        a
    }
}

/// The states of one node: in index order, and in the order of each feature's values (ties in
/// index order), so that no node sorts — the root sorts once, and each split partitions every
/// list stably, keeping its order.
struct Rows {
    idx: Vec<usize>,
    sorted: Vec<Vec<usize>>,
}

/// The best split of `rows`: (feature, threshold, score gain), if some split leaves each side
/// `min_leaf` states.
fn best_split(data: &Data, rows: &Rows, min_leaf: usize) -> Option<(usize, f32, f64)> {
    let n = rows.idx.len();
    let w = data.width();
    let mut total = vec![0.0; w];
    for k in &rows.idx {
        data.add(*k, &mut total, 1.0);
    }
    let parent = Data::score(&total, n as f64);
    let mut best: Option<(usize, f32, f64)> = None;
    let (mut left, mut right) = (vec![0.0; w], vec![0.0; w]);
    for (f, order) in rows.sorted.iter().enumerate() {
        left.fill(0.0);
        right.copy_from_slice(&total);
        for i in 0..n - 1 {
            data.add(order[i], &mut left, 1.0);
            data.add(order[i], &mut right, -1.0);
            let (a, b) = (data.x(order[i], f), data.x(order[i + 1], f));
            if a == b || i + 1 < min_leaf || n - i - 1 < min_leaf {
                continue;
            }
            let gain = Data::score(&left, (i + 1) as f64) + Data::score(&right, (n - i - 1) as f64) - parent;
            if gain > 1e-12 * (1.0 + parent.abs()) && best.is_none_or(|(_, _, g)| gain > g) {
                best = Some((f, threshold_between(a, b), gain));
            }
        }
    }
    best
}

/// Split `rows` by `goes_left` (indexed by state), every list keeping its order.
fn partition(rows: Rows, goes_left: &[bool]) -> (Rows, Rows) {
    let (yes, no): (Vec<usize>, Vec<usize>) = rows.idx.into_iter().partition(|k| goes_left[*k]);
    let (mut sy, mut sn) = (Vec::with_capacity(rows.sorted.len()), Vec::with_capacity(rows.sorted.len()));
    for list in rows.sorted {
        let (a, b): (Vec<usize>, Vec<usize>) = list.into_iter().partition(|k| goes_left[*k]);
        sy.push(a);
        sn.push(b);
    }
    (Rows { idx: yes, sorted: sy }, Rows { idx: no, sorted: sn })
}

fn grow(data: &Data, rows: Rows, depth: usize, opts: &CartOptions, goes_left: &mut [bool]) -> Built {
    let leaf = |rows: &Rows| Built::Leaf(data.leaf(&rows.idx));
    if depth >= opts.max_depth || rows.idx.len() < 2 * opts.min_samples_leaf.max(1) || data.pure(&rows.idx) {
        return leaf(&rows);
    }
    let Some((f, t, _)) = best_split(data, &rows, opts.min_samples_leaf.max(1)) else {
        return leaf(&rows);
    };
    for k in &rows.idx {
        goes_left[*k] = data.x(*k, f) <= t;
    }
    let (yes, no) = partition(rows, goes_left);
    let then = grow(data, yes, depth + 1, opts, goes_left);
    let otherwise = grow(data, no, depth + 1, opts, goes_left);
    // two leaves that act alike are one leaf (the guard decides nothing)
    if let (Built::Leaf(Leaf::Action(a)), Built::Leaf(Leaf::Action(b))) = (&then, &otherwise) {
        if a == b {
            return Built::Leaf(Leaf::Action(*a));
        }
    }
    Built::Split { guard: Guard::axis(f, t), then: Box::new(then), otherwise: Box::new(otherwise) }
}

/// Lay `b` out parents first into `nodes`; returns its root's index.
fn lay_out(b: Built, nodes: &mut Vec<Node>) -> usize {
    let k = nodes.len();
    match b {
        Built::Leaf(l) => nodes.push(Node::Leaf(l)),
        Built::Split { guard, then, otherwise } => {
            nodes.push(Node::Leaf(Leaf::Action(0))); // placeholder, filled below
            let t = lay_out(*then, nodes);
            let o = lay_out(*otherwise, nodes);
            nodes[k] = Node::Split { guard, then: t, otherwise: o };
        }
    }
    k
}

/// Fit a CART tree to `states` (`dim` values each, row-major) and their targets.
pub fn fit(states: &[f32], dim: usize, targets: &Targets, opts: &CartOptions) -> DecisionTree {
    let n = states.len() / dim;
    assert!(n > 0, "CART needs states");
    let data = Data { states, dim, targets };
    let sorted = (0..dim)
        .map(|f| {
            let mut order: Vec<usize> = (0..n).collect();
            order.sort_by(|p, q| data.x(*p, f).total_cmp(&data.x(*q, f)));
            order
        })
        .collect();
    let rows = Rows { idx: (0..n).collect(), sorted };
    let built = grow(&data, rows, 0, opts, &mut vec![false; n]);
    let mut nodes = Vec::new();
    lay_out(built, &mut nodes);
    let out_dim = data.width();
    DecisionTree::new(dim, out_dim, nodes).expect("CART lays out a valid tree")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thresholds_are_short_and_separate() {
        assert_eq!(threshold_between(0.0495, 0.0512), 0.05);
        assert_eq!(threshold_between(0.0498, 0.0512), 0.0502, "0.05 is outside the gap's middle half");
        assert_eq!(threshold_between(1.0, 3.0), 2.0);
        let (a, b) = (1.0f32, f32::from_bits(1.0f32.to_bits() + 1));
        let t = threshold_between(a, b);
        assert!(a <= t && t < b);
    }

    #[test]
    fn a_conjunction_needs_depth_two_and_gets_it_exactly() {
        // labels = (x0 > 0.5) and (x1 > 0.3) on a 10 x 10 lattice: depth 1 cannot, depth 2 can
        // (greedy CART finds it: the x0 split gains on its own; XOR, where no single split
        // gains, is the classic case greedy growth misses)
        let mut states = Vec::new();
        let mut labels = Vec::new();
        for i in 0..10 {
            for j in 0..10 {
                let (x, y) = (i as f32 / 9.0, j as f32 / 9.0);
                states.extend([x, y]);
                labels.push(usize::from(x > 0.5 && y > 0.3));
            }
        }
        let targets = Targets::Classes { labels: &labels, n: 2 };
        let acc = |t: &DecisionTree| {
            let mut out = [0.0; 2];
            (0..100)
                .filter(|k| {
                    t.forward(&states[k * 2..k * 2 + 2], &mut out);
                    usize::from(out[1] > out[0]) == labels[*k]
                })
                .count()
        };
        let deep = fit(&states, 2, &targets, &CartOptions { max_depth: 2, min_samples_leaf: 1 });
        assert_eq!(acc(&deep), 100);
        assert_eq!(deep.num_leaves(), 3, "x0 <= t: 0; else x1 <= t': 0 else 1");
        let shallow = fit(&states, 2, &targets, &CartOptions { max_depth: 1, min_samples_leaf: 1 });
        assert!(acc(&shallow) < 100);
    }

    #[test]
    fn regression_leaves_hold_the_mean_of_their_states() {
        // y = 1 for x <= 0.3, 5 for x > 0.3: one split at a threshold between 0.3 and 0.4
        let states: Vec<f32> = (0..10).map(|i| i as f32 / 10.0).collect();
        let values: Vec<f32> = states.iter().map(|x| if *x <= 0.3 { 1.0 } else { 5.0 }).collect();
        let t = fit(
            &states,
            1,
            &Targets::Values { values: &values, dim: 1 },
            &CartOptions { max_depth: 3, min_samples_leaf: 1 },
        );
        let mut out = [0.0];
        t.forward(&[0.3], &mut out);
        assert_eq!(out[0], 1.0);
        t.forward(&[0.4], &mut out);
        assert_eq!(out[0], 5.0);
        assert_eq!(t.num_leaves(), 2, "pure leaves stop growing");
    }
}
