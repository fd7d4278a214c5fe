//! PIRL / NDPS (Verma et al. 2018, "Programmatically Interpretable Reinforcement Learning"):
//! neurally directed program search. The grammar, written for these envs:
//!
//! ```text
//! P ::= if (w · x <= t) then P else P      -- a linear guard of the state
//!     | a                                  -- discrete: one action
//!     | clip(b + K x)                      -- continuous: an affine (PD-like) controller
//! ```
//!
//! A sketch is the full program of depth `d` (`2^d − 1` guards, `2^d` leaves), for every
//! `d ≤ max_depth`. Its guard constants are tuned by CMA-ES against the teacher on a state set
//! grown by DAgger; given the guards, the leaves are solved exactly — the action with the
//! least summed teacher cost `−log π_teacher(a|s)` over the leaf's states (discrete), or the
//! ridge least-squares affine fit of the teacher's clipped actions (continuous) — so the
//! search is over the partition only. The search starts each guard at the split of a CART
//! tree of the same depth (then free to tilt into any linear guard); states are standardized
//! for the search and the program written back in the env's raw units. Candidates — every
//! sketch of a round — are ranked by their mean return on held-out episodes (then by imitation
//! loss, then by size); each round's best drives the next round's episodes, labelled by the
//! teacher, and the best round's is kept (`imitate::dagger`: ties keep the earlier round).
//! Verma et al. tune with Bayesian optimization; CMA-ES is used here because the loss is
//! piecewise constant in the guards (a guard moves whole states between leaves), where a
//! Gaussian process's smoothness buys nothing, and because it scales to the 27 guard constants
//! of a depth-2 LunarLander sketch.

use super::cart::{self, CartOptions, Targets};
use super::{cmaes, labels, teacher_outputs, tree_policy, BaselineError, Fitted, PirlConfig, Round};
use crate::envs::{make, Space};
use crate::imitate::{dagger, fidelity, record, Labelled};
use crate::nn::{DecisionTree, Guard, Leaf, Node};
use crate::policy::{evaluate, PolicyFile, PolicyKind, Score};
use crate::seeds::{self, SELECTION_SEED};
use nalgebra::{DMatrix, DVector};
use rand::seq::SliceRandom;

/// Per-dimension standardization `z = (x − mean) / scale` of the search.
struct Standard {
    mean: Vec<f64>,
    scale: Vec<f64>,
}

impl Standard {
    fn of(data: &Labelled) -> Self {
        let (n, d) = (data.len().max(1) as f64, data.state_dim);
        let mut mean = vec![0.0; d];
        let mut sq = vec![0.0; d];
        for row in data.states.chunks(d) {
            for i in 0..d {
                mean[i] += row[i] as f64 / n;
                sq[i] += (row[i] as f64).powi(2) / n;
            }
        }
        let scale = mean
            .iter()
            .zip(&sq)
            .map(|(m, s)| (s - m * m).max(0.0).sqrt())
            .map(|s| if s > 1e-8 { s } else { 1.0 })
            .collect();
        Standard { mean, scale }
    }
}

/// What the leaves imitate, per state of the tuning set.
enum Teach {
    /// `[n × actions]` teacher costs `−log π(a|s)`.
    Costs { costs: Vec<f64>, actions: usize },
    /// `[n × dim]` clipped teacher actions, and the action box.
    Targets { targets: Vec<f64>, dim: usize, low: Vec<f64>, high: Vec<f64> },
}

/// The tuning problem of one round: standardized states and what each leaf imitates.
struct Problem {
    n_in: usize,
    z: Vec<f64>,
    teach: Teach,
}

/// The leaves a partition gets: actions, or affine coefficients `[1, z]` per output.
enum Leaves {
    Actions(Vec<usize>),
    Affine(Vec<Vec<Vec<f64>>>),
}

fn guards(depth: usize) -> usize {
    (1 << depth) - 1
}

impl Problem {
    fn rows(&self) -> usize {
        self.z.len() / self.n_in
    }
    /// The leaf (0..2^depth) state `k` reaches under guard constants `p`.
    fn route(&self, p: &[f64], depth: usize, k: usize) -> usize {
        let z = &self.z[k * self.n_in..(k + 1) * self.n_in];
        let width = self.n_in + 1;
        let mut g = 0;
        for _ in 0..depth {
            let w = &p[g * width..(g + 1) * width];
            let v: f64 = w[..self.n_in].iter().zip(z).map(|(a, b)| a * b).sum();
            g = if v <= w[self.n_in] { 2 * g + 1 } else { 2 * g + 2 };
        }
        g - guards(depth)
    }

    /// The best leaves for guards `p`, and the loss they leave.
    fn solve(&self, p: &[f64], depth: usize) -> (Leaves, f64) {
        let n_leaves = 1 << depth;
        let n = self.rows();
        let route: Vec<usize> = (0..n).map(|k| self.route(p, depth, k)).collect();
        match &self.teach {
            Teach::Costs { costs, actions } => {
                let mut sums = vec![0.0; n_leaves * actions];
                for (k, l) in route.iter().enumerate() {
                    for a in 0..*actions {
                        sums[l * actions + a] += costs[k * actions + a];
                    }
                }
                let mut loss = 0.0;
                let acts = (0..n_leaves)
                    .map(|l| {
                        let s = &sums[l * actions..(l + 1) * actions];
                        let best = (0..*actions).fold(0, |b, a| if s[a] < s[b] { a } else { b });
                        loss += s[best];
                        best
                    })
                    .collect();
                (Leaves::Actions(acts), loss / n.max(1) as f64)
            }
            Teach::Targets { targets, dim, low, high } => {
                let m = self.n_in + 1;
                let mut xtx = vec![DMatrix::<f64>::zeros(m, m); n_leaves];
                let mut xty = vec![DMatrix::<f64>::zeros(m, *dim); n_leaves];
                let mut counts = vec![0usize; n_leaves];
                let mut feat = vec![1.0; m];
                for (k, l) in route.iter().enumerate() {
                    feat[1..].copy_from_slice(&self.z[k * self.n_in..(k + 1) * self.n_in]);
                    let f = DVector::from_column_slice(&feat);
                    xtx[*l] += &f * f.transpose();
                    let y = DMatrix::from_row_slice(1, *dim, &targets[k * dim..(k + 1) * dim]);
                    xty[*l] += &f * y;
                    counts[*l] += 1;
                }
                let coefs: Vec<Vec<Vec<f64>>> = (0..n_leaves)
                    .map(|l| {
                        let ridge = 1e-3 * (counts[l] as f64).max(1.0);
                        let a = &xtx[l] + DMatrix::<f64>::identity(m, m) * ridge;
                        let beta = a.cholesky().map(|c| c.solve(&xty[l])).unwrap_or_else(|| DMatrix::zeros(m, *dim));
                        (0..*dim).map(|o| beta.column(o).iter().copied().collect()).collect()
                    })
                    .collect();
                let mut loss = 0.0;
                for (k, l) in route.iter().enumerate() {
                    let z = &self.z[k * self.n_in..(k + 1) * self.n_in];
                    for o in 0..*dim {
                        let c = &coefs[*l][o];
                        let pred = c[0] + c[1..].iter().zip(z).map(|(a, b)| a * b).sum::<f64>();
                        loss += (pred.clamp(low[o], high[o]) - targets[k * dim + o]).powi(2);
                    }
                }
                (Leaves::Affine(coefs), loss / n.max(1) as f64)
            }
        }
    }
}

/// The program of guards `p` and `leaves` in the env's raw units.
fn program(p: &[f64], depth: usize, leaves: &Leaves, std: &Standard, out_dim: usize) -> DecisionTree {
    let n_in = std.mean.len();
    let width = n_in + 1;
    // w · z <= c  with z = (x − μ)/s   <=>   Σ (w_i / s_i) x_i <= c + Σ w_i μ_i / s_i
    let raw = |w: &[f64], c0: f64| -> (Vec<(usize, f32)>, f64) {
        let mut c = c0;
        let mut terms = Vec::new();
        for i in 0..n_in {
            if w[i] != 0.0 {
                terms.push((i, (w[i] / std.scale[i]) as f32));
                c -= w[i] * std.mean[i] / std.scale[i];
            }
        }
        (terms, c)
    };
    fn build(g: usize, depth: usize, f: &mut dyn FnMut(usize) -> Node, nodes: &mut Vec<Node>) -> usize {
        let k = nodes.len();
        nodes.push(f(g));
        if g < guards(depth) {
            let then = build(2 * g + 1, depth, f, nodes);
            let otherwise = build(2 * g + 2, depth, f, nodes);
            if let Node::Split { then: t, otherwise: o, .. } = &mut nodes[k] {
                (*t, *o) = (then, otherwise);
            }
        }
        k
    }
    let mut node_of = |g: usize| -> Node {
        if g < guards(depth) {
            let w = &p[g * width..(g + 1) * width];
            let (mut terms, _) = raw(&w[..n_in], 0.0);
            if terms.is_empty() {
                terms.push((0, 0.0));
            }
            // threshold: c + Σ w_i μ_i / s_i
            let t = w[n_in] + (0..n_in).map(|i| w[i] * std.mean[i] / std.scale[i]).sum::<f64>();
            Node::Split { guard: Guard { terms, threshold: t as f32 }, then: 0, otherwise: 0 }
        } else {
            let l = g - guards(depth);
            match leaves {
                Leaves::Actions(a) => Node::Leaf(Leaf::Action(a[l])),
                Leaves::Affine(c) => {
                    let (bias, terms): (Vec<f32>, Vec<Vec<(usize, f32)>>) = (0..out_dim)
                        .map(|o| {
                            let (terms, minus) = raw(&c[l][o][1..], 0.0);
                            ((c[l][o][0] + minus) as f32, terms)
                        })
                        .unzip();
                    Node::Leaf(Leaf::Affine { bias, terms })
                }
            }
        }
    };
    let mut nodes = Vec::new();
    build(0, depth, &mut node_of, &mut nodes);
    DecisionTree::new(n_in, out_dim, nodes).expect("a full sketch is a valid tree")
}

/// Guard constants of a depth-`depth` sketch placed on a CART tree's splits (standardized);
/// where CART stopped early a guard sends every state to `then`.
fn cart_start(data: &Labelled, std: &Standard, depth: usize, discrete: Option<usize>) -> Vec<f64> {
    let n_in = data.state_dim;
    let width = n_in + 1;
    let mut p = vec![0.0; guards(depth) * width];
    for g in 0..guards(depth) {
        p[g * width] = 1.0;
        p[g * width + n_in] = 5.0;
    }
    if depth == 0 {
        return p;
    }
    let opts = CartOptions { max_depth: depth, min_samples_leaf: 1 };
    let tree = match discrete {
        Some(n) => cart::fit(&data.states, n_in, &Targets::Classes { labels: &labels(data), n }, &opts),
        None => cart::fit(&data.states, n_in, &Targets::Values { values: &data.actions, dim: data.action_dim }, &opts),
    };
    fn place(tree: &DecisionTree, k: usize, g: usize, depth: usize, std: &Standard, p: &mut [f64]) {
        if g >= guards(depth) {
            return;
        }
        if let Node::Split { guard, then, otherwise } = &tree.nodes()[k] {
            let n_in = std.mean.len();
            let i = guard.axis_index().expect("CART guards are axis-aligned");
            let row = &mut p[g * (n_in + 1)..(g + 1) * (n_in + 1)];
            row.fill(0.0);
            row[i] = 1.0;
            row[n_in] = (guard.threshold as f64 - std.mean[i]) / std.scale[i];
            place(tree, *then, 2 * g + 1, depth, std, p);
            place(tree, *otherwise, 2 * g + 2, depth, std, p);
        }
    }
    place(&tree, 0, 0, depth, std, &mut p);
    p
}

/// The tuning problem on (a random subset of) `data`.
fn problem(
    data: &Labelled,
    outputs: &[f32],
    std: &Standard,
    space: &Space,
    limit: usize,
    rng: &mut seeds::Rng,
) -> Problem {
    let n_in = data.state_dim;
    let mut rows: Vec<usize> = (0..data.len()).collect();
    if rows.len() > limit {
        rows.shuffle(rng);
        rows.truncate(limit);
    }
    let z = rows
        .iter()
        .flat_map(|k| (0..n_in).map(move |i| (data.states[k * n_in + i] as f64 - std.mean[i]) / std.scale[i]))
        .collect();
    let teach = match space {
        Space::Discrete(a) => {
            let costs = rows
                .iter()
                .flat_map(|k| {
                    let o = &outputs[k * a..(k + 1) * a];
                    let m = o.iter().fold(f32::NEG_INFINITY, |x, v| x.max(*v)) as f64;
                    let lse = m + o.iter().map(|v| (*v as f64 - m).exp()).sum::<f64>().ln();
                    o.iter().map(move |v| lse - *v as f64).collect::<Vec<_>>()
                })
                .collect();
            Teach::Costs { costs, actions: *a }
        }
        Space::Box(b) => {
            let dim = b.dim();
            let targets =
                rows.iter().flat_map(|k| data.actions[k * dim..(k + 1) * dim].iter().map(|v| *v as f64)).collect();
            Teach::Targets {
                targets,
                dim,
                low: b.low.iter().map(|v| *v as f64).collect(),
                high: b.high.iter().map(|v| *v as f64).collect(),
            }
        }
    };
    Problem { n_in, z, teach }
}

/// Whether a sketch returning `ret` (its fit `r`) ranks above one returning `b` (`s`) as its
/// round's candidate: by return, then by imitation loss, then by fewer constants. (Across
/// rounds the DAgger loop's rule decides: ties keep the earlier round.)
fn better(ret: f64, r: &Round, b: f64, s: &Round) -> bool {
    ret > b || (ret == b && (r.loss < s.loss || (r.loss == s.loss && r.constants < s.constants)))
}

/// PIRL over `teacher` in `env_id`; `on_round(round, rounds)` reports progress.
pub fn pirl(
    teacher: &PolicyFile,
    env_id: &str,
    cfg: &PirlConfig,
    seed: u64,
    mut on_round: impl FnMut(usize, usize),
) -> Result<Fitted, BaselineError> {
    cfg.validate().map_err(BaselineError::Config)?;
    let spec = make(env_id)?.spec().clone();
    let (discrete, action_dim) = match &spec.action_space {
        Space::Discrete(n) => (Some(*n), 1),
        Space::Box(b) => (None, b.dim()),
    };
    let out_dim = spec.action_space.num_outputs();
    let mut rng = seeds::stream(seed, seeds::PIRL);
    let mut teacher_run = teacher.runner();
    let mut data = Labelled { state_dim: spec.obs_dim(), action_dim, ..Default::default() };
    let mut outputs = Vec::new();
    // each sketch's guard constants, carried from round to round (None: start from CART)
    let mut starts: Vec<Option<Vec<f64>>> = vec![None; cfg.max_depth + 1];
    let mut rounds = Vec::new();
    let kept = dagger(&cfg.dagger_schedule(seed), None, |r, eps, driver: Option<&PolicyFile>| {
        on_round(r, cfg.rounds);
        record(env_id, driver.unwrap_or(teacher), &mut teacher_run, eps.count, eps.first_seed, &mut data)?;
        let from = outputs.len() / teacher.out_dim();
        teacher_outputs(teacher, &data, from, &mut outputs);
        let std = Standard::of(&data);
        let prob = problem(&data, &outputs, &std, &spec.action_space, cfg.fit_states, &mut rng);
        let mut round_best: Option<(Score, Round, PolicyFile)> = None;
        for depth in 0..=cfg.max_depth {
            // restart 0 goes on from the sketch's last constants, the others from CART's splits
            // (their CMA-ES samples differ); the candidate that returns most carries on
            let mut depth_best: Option<(f64, f64, Vec<f64>)> = None;
            for restart in 0..if depth == 0 { 1 } else { cfg.restarts.max(1) } {
                let start = match (&starts[depth], restart) {
                    (Some(p), 0) => p.clone(),
                    _ => cart_start(&data, &std, depth, discrete),
                };
                let tuned = if depth == 0 {
                    start
                } else {
                    let loss = |p: &[f64]| prob.solve(p, depth).1;
                    cmaes::minimize(&loss, &start, 0.5, cfg.generations, 0, &mut rng).x
                };
                let (leaves, loss) = prob.solve(&tuned, depth);
                let tree = program(&tuned, depth, &leaves, &std, out_dim);
                let (nodes, constants) = (tree.num_nodes(), tree.num_constants());
                let policy = tree_policy(tree, teacher, PolicyKind::Pirl);
                let score = Score::from(&evaluate(&policy, env_id, cfg.select_episodes, SELECTION_SEED)?);
                let ret = score.mean;
                if depth_best.as_ref().is_none_or(|(b, l, _)| ret > *b || (ret == *b && loss < *l)) {
                    depth_best = Some((ret, loss, tuned));
                }
                let round = Round { states: data.len(), selection_return: ret, nodes, constants, loss };
                // the round's candidate among its sketches; equal returns (CartPole's 500s): the
                // closer imitation wins, then the smaller program
                if round_best.as_ref().is_none_or(|(b, r, _)| better(ret, &round, b.mean, r)) {
                    round_best = Some((score, round, policy));
                }
            }
            starts[depth] = depth_best.map(|(_, _, p)| p);
        }
        let (score, round, policy) = round_best.expect("depth 0 always runs");
        rounds.push(round);
        Ok::<_, BaselineError>((policy, score))
    })?;
    let (policy, kept) = (kept.candidate, kept.round);
    let fidelity = fidelity(&policy, &data);
    Ok(Fitted { policy, rounds, kept, fidelity })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Standardization and the raw program agree: the program's leaf for a state is the
    /// leaf the standardized search routes it to.
    #[test]
    fn the_raw_program_routes_as_the_search() {
        let mut data = Labelled { state_dim: 2, action_dim: 1, ..Default::default() };
        for k in 0..50 {
            let (x, y) = (k as f32 * 0.37 - 4.0, (k as f32 * 1.3).sin() * 10.0 + 3.0);
            data.states.extend([x, y]);
            data.actions.push(if x + 0.1 * y > 0.0 { 1.0 } else { 0.0 });
        }
        let std = Standard::of(&data);
        let outputs: Vec<f32> =
            data.actions.iter().flat_map(|a| if *a > 0.5 { [0.0, 3.0] } else { [3.0, 0.0] }).collect();
        let mut rng = seeds::stream(0, seeds::PIRL);
        let prob = problem(&data, &outputs, &std, &Space::Discrete(2), 1000, &mut rng);
        let p = vec![0.8, -0.3, 0.2, 0.1, 1.0, -0.5, -1.0, 0.4, 0.0];
        let (leaves, _) = prob.solve(&p, 2);
        let tree = program(&p, 2, &leaves, &std, 2);
        let Leaves::Actions(acts) = &leaves else { panic!() };
        let mut out = [0.0f32; 2];
        for k in 0..50 {
            let l = prob.route(&p, 2, k);
            tree.forward(&data.states[k * 2..k * 2 + 2], &mut out);
            assert_eq!(crate::policy::argmax(&out), acts[l], "state {k}");
        }
    }
}
