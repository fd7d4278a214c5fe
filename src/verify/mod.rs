//! Verification: ranges of a `ReluNet`'s outputs over boxes of the state space — sampled
//! lower estimates (`random`, and `bayesopt`: Gaussian-process Bayesian optimization), and a sound and complete one (`exact`: linear bound propagation
//! closed by branch and bound against concrete witnesses). Independent of any training code.

pub mod bayesopt;
pub mod bounds;
pub mod exact;
pub mod grid;
pub mod input_box;
pub mod input_split;
pub mod property;
pub mod relu_bab;
pub mod search_compare;
pub mod tree_sets;
pub mod vnnlib;

pub use exact::{exact_range, ExactOptions};
pub use input_box::{parse_box, InputBox};

use crate::nn::ReluNet;
use crate::seeds;
use rand::RngExt;
use serde::Serialize;

/// A branch-and-bound node ordered by its bound alone: a `BinaryHeap` of them pops the node
/// with the largest bound first.
pub(crate) struct Bounded<T> {
    pub bound: f64,
    pub node: T,
}
impl<T> PartialEq for Bounded<T> {
    fn eq(&self, o: &Self) -> bool {
        self.bound == o.bound
    }
}
impl<T> Eq for Bounded<T> {}
impl<T> PartialOrd for Bounded<T> {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl<T> Ord for Bounded<T> {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.bound.total_cmp(&o.bound)
    }
}

/// The range of one output over a box, with the points where the extremes were seen.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct Range {
    pub min: f64,
    pub max: f64,
    pub argmin: Vec<f64>,
    pub argmax: Vec<f64>,
    /// `min`/`max` are sound bounds within tolerance of the true extremes.
    pub exact: bool,
}

/// The network evaluated in f64 on `x` (the real-valued function of its f32 weights).
pub fn eval_f64(net: &ReluNet, x: &[f64]) -> Vec<f64> {
    bounds::NetF64::from_net(net).eval_all(x)
}

/// Ranges seen on `samples` uniform points of `bx` (a lower estimate of the true range).
pub fn random_ranges(net: &ReluNet, bx: &InputBox, samples: usize, seed: u64) -> Vec<Range> {
    let mut rng = seeds::stream(seed, seeds::RANDOM_RANGES);
    let f = bounds::NetF64::from_net(net);
    let n_out = net.out_dim();
    let mut out: Vec<Range> = (0..n_out)
        .map(|_| Range { min: f64::INFINITY, max: f64::NEG_INFINITY, argmin: vec![], argmax: vec![], exact: false })
        .collect();
    for _ in 0..samples.max(1) {
        let x: Vec<f64> = bx.iter().map(|(lo, hi)| (lo + (hi - lo) * rng.random::<f64>()).clamp(*lo, *hi)).collect();
        let y = f.eval_all(&x);
        for (r, v) in out.iter_mut().zip(y) {
            if v < r.min {
                r.min = v;
                r.argmin = x.clone();
            }
            if v > r.max {
                r.max = v;
                r.argmax = x.clone();
            }
        }
    }
    out
}
