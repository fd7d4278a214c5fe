//! Grids of hypercubes over the state space and verification of a policy on every cube.

use super::{exact_range, random_ranges, ExactOptions, InputBox, Range};
use crate::envs::Space;
use crate::nn::ReluNet;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// One axis of a grid: cells of width `step` from `min` to `max`, or — for a dimension that
/// takes only some values, such as LunarLander's leg contacts (0 or 1) — one point cell per
/// value of `values` (`min`, `max` and `step` are then left out).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridAxis {
    #[serde(default)]
    pub min: f64,
    #[serde(default)]
    pub max: f64,
    #[serde(default)]
    pub step: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub values: Option<Vec<f64>>,
}

/// A grid: one axis per state dimension.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    pub axes: Vec<GridAxis>,
}

impl GridAxis {
    /// Number of cells (the last one may be narrower when `step` does not divide the span).
    pub fn cells(&self) -> usize {
        match &self.values {
            Some(v) => v.len(),
            None => (((self.max - self.min) / self.step) - 1e-9).ceil().max(1.0) as usize,
        }
    }
    /// The interval of cell `k` (a point for a discrete axis).
    pub fn cell(&self, k: usize) -> (f64, f64) {
        if let Some(v) = &self.values {
            return (v[k], v[k]);
        }
        let lo = self.min + k as f64 * self.step;
        (lo, (lo + self.step).min(self.max))
    }
}

impl Grid {
    /// Check that every axis is a finite, non-empty span with a positive step.
    pub fn validate(&self, dims: usize) -> Result<(), String> {
        if self.axes.len() != dims {
            return Err(format!("grid has {} axes, the state has {dims} dimensions", self.axes.len()));
        }
        for (d, a) in self.axes.iter().enumerate() {
            if let Some(v) = &a.values {
                if v.is_empty() || v.iter().any(|x| !x.is_finite()) || v.windows(2).any(|w| w[0] >= w[1]) {
                    return Err(format!("grid axis {d}: values must be finite and increasing, got {v:?}"));
                }
                continue;
            }
            if !(a.min.is_finite() && a.max.is_finite() && a.step.is_finite()) || a.max <= a.min || a.step <= 0.0 {
                return Err(format!("grid axis {d}: need finite min < max and step > 0, got {a:?}"));
            }
        }
        Ok(())
    }
    /// Number of hypercubes.
    pub fn len(&self) -> usize {
        self.axes.iter().map(GridAxis::cells).product()
    }
    /// Whether the grid has no cube (never, once validated).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Cube number `i` (axis 0 varies fastest).
    pub fn cube(&self, mut i: usize) -> InputBox {
        self.axes
            .iter()
            .map(|a| {
                let n = a.cells();
                let k = i % n;
                i /= n;
                a.cell(k)
            })
            .collect()
    }
}

/// The verification result of one cube.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CubeResult {
    pub index: usize,
    pub bounds: InputBox,
    /// One range per policy output (logit or action mean).
    pub ranges: Vec<Range>,
    /// Discrete: the paper's rule — the action with the largest max, plus every action whose
    /// range overlaps that action's range. Continuous: empty (the ranges are the means').
    pub actions: Vec<usize>,
    /// Discrete, exact method: the actions that are the argmax somewhere in the cube, decided
    /// on `f_a − f_b` over the cube (a subset of `actions`; never misses one that is).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub argmax_actions: Vec<usize>,
    /// Whether every action of `argmax_actions` was shown by a witness state where it is the
    /// argmax (else some are kept only because they could not be excluded).
    #[serde(default)]
    pub argmax_exact: bool,
}

/// The actions that are the (weak) argmax of `net` somewhere in `bx`, decided exactly: `a` is
/// out when no state of the box has `f_a >= f_b` for every other `b` (a sound proof: first one
/// pair at a time, then jointly); it is in, shown, when a witness state makes it the argmax;
/// otherwise (the box budget ran out) it stays in, unshown (the second value is then false).
pub fn argmax_set(net: &ReluNet, bx: &InputBox, opts: &ExactOptions) -> (Vec<usize>, bool) {
    use super::exact::{decide_nonnegative, Decision};
    use super::property::objective;
    use super::vnnlib::Constraint;
    let n = net.out_dim();
    let f = crate::nn::NetF64::from_net(net);
    // f_b - f_a <= 0
    let beats = |a: usize, b: usize| {
        let mut coef = vec![0.0; n];
        coef[b] = 1.0;
        coef[a] = -1.0;
        Constraint { coef, constant: 0.0 }
    };
    let (mut set, mut all_shown) = (Vec::new(), true);
    for a in 0..n {
        let cons: Vec<Constraint> = (0..n).filter(|b| *b != a).map(|b| beats(a, b)).collect();
        // one pair that a never beats rules a out; with one other action that pair decides all
        let mut pair = None;
        for c in &cons {
            let d = decide_nonnegative(objective(&f, std::slice::from_ref(c)), bx, opts, None);
            if matches!(d, Decision::Below { .. }) || cons.len() == 1 {
                pair = Some(d);
                break;
            }
        }
        let d = pair.unwrap_or_else(|| decide_nonnegative(objective(&f, &cons), bx, opts, None));
        match d {
            Decision::Below { .. } => {}
            Decision::Reached { .. } => set.push(a),
            Decision::Open { .. } => {
                set.push(a);
                all_shown = false;
            }
        }
    }
    (set, all_shown)
}

/// How ranges are computed.
#[derive(Clone, Copy, Debug)]
pub enum Method {
    Random { samples: usize },
    BayesOpt(super::bayesopt::BayesOptOptions),
    Exact(ExactOptions),
}

impl Method {
    /// The range of every output of `net` over `bx`; `seed` picks the sampling methods' stream
    /// (a grid gives each cube its index).
    pub fn ranges(&self, net: &ReluNet, bx: &InputBox, seed: u64) -> Vec<Range> {
        match self {
            Method::Random { samples } => random_ranges(net, bx, *samples, seed),
            Method::BayesOpt(opts) => super::bayesopt::bayesopt_ranges(net, bx, opts, seed),
            Method::Exact(opts) => (0..net.out_dim()).map(|j| exact_range(net, bx, j, opts)).collect(),
        }
    }
}

/// Actions the policy may take in a cube, by the paper's overlap rule.
pub fn action_set(ranges: &[Range]) -> Vec<usize> {
    let best = (0..ranges.len()).max_by(|a, b| ranges[*a].max.total_cmp(&ranges[*b].max)).expect("outputs");
    (0..ranges.len()).filter(|&a| a == best || ranges[a].max >= ranges[best].min).collect()
}

/// Verify `net` on the cubes `[start, end)` of `grid`, in parallel over cubes.
pub fn verify_grid(
    net: &ReluNet,
    space: &Space,
    grid: &Grid,
    range: std::ops::Range<usize>,
    method: Method,
    progress: &(dyn Fn() + Sync),
) -> Vec<CubeResult> {
    range
        .into_par_iter()
        .map(|i| {
            let bx = grid.cube(i);
            let ranges = method.ranges(net, &bx, i as u64);
            let discrete = matches!(space, Space::Discrete(_));
            let actions = if discrete { action_set(&ranges) } else { Vec::new() };
            let (argmax_actions, argmax_exact) = match method {
                Method::Exact(opts) if discrete => argmax_set(net, &bx, &opts),
                _ => (Vec::new(), false),
            };
            progress();
            CubeResult { index: i, bounds: bx, ranges, actions, argmax_actions, argmax_exact }
        })
        .collect()
}

/// A verified grid: what `verify.json` holds.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct GridReport {
    pub env: String,
    pub policy_kind: crate::policy::PolicyKind,
    pub method: String,
    pub grid: Grid,
    pub seconds: f64,
    /// Cubes where every output's range is exact.
    pub exact_cubes: usize,
    /// Which slice of the grid this report holds (`--shard K/N`); none for a whole grid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
    pub cubes: Vec<CubeResult>,
}

/// Slice `k` (0-based) of `n` equal slices of a grid's cubes, for spreading one grid over a
/// batch scheduler's array job (e.g. Slurm `--array=0-(N-1)`, then `verify merge`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub k: usize,
    pub n: usize,
    /// The cubes `[start, end)` of the grid in this slice.
    pub start: usize,
    pub end: usize,
}

impl Shard {
    /// Parse `"K/N"` (0 <= K < N) for a grid of `len` cubes.
    pub fn parse(text: &str, len: usize) -> Result<Shard, String> {
        let bad = || format!("--shard '{text}': expected K/N with 0 <= K < N, e.g. 0/4");
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (k.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        if n == 0 || k >= n {
            return Err(bad());
        }
        Ok(Shard { k, n, start: k * len / n, end: (k + 1) * len / n })
    }
}

/// Join shard reports of one grid into the whole report: same env, policy kind, method and
/// grid, and every cube exactly once.
pub fn merge(mut parts: Vec<GridReport>) -> Result<GridReport, String> {
    let first = parts.first().ok_or("verify merge needs at least one report")?.clone();
    for (i, p) in parts.iter().enumerate() {
        if p.env != first.env || p.policy_kind != first.policy_kind || p.method != first.method || p.grid != first.grid
        {
            return Err(format!(
                "report {} is of {} {:?} ({}) on another grid or method than report 0 ({} {:?}, {})",
                i + 1,
                p.env,
                p.policy_kind,
                p.method,
                first.env,
                first.policy_kind,
                first.method
            ));
        }
    }
    let len = first.grid.len();
    let mut seen = vec![false; len];
    let mut cubes = Vec::with_capacity(len);
    for p in parts.iter_mut() {
        for c in p.cubes.drain(..) {
            if c.index >= len {
                return Err(format!("cube {} is outside the grid of {len} cubes", c.index));
            }
            if std::mem::replace(&mut seen[c.index], true) {
                return Err(format!("cube {} is in more than one report", c.index));
            }
            cubes.push(c);
        }
    }
    if let Some(missing) = seen.iter().position(|s| !s) {
        let count = seen.iter().filter(|s| !**s).count();
        return Err(format!("{count} cubes are in no report (the first: cube {missing}); is a shard missing?"));
    }
    cubes.sort_by_key(|c| c.index);
    Ok(GridReport {
        seconds: parts.iter().map(|p| p.seconds).sum(),
        exact_cubes: cubes.iter().filter(|c| c.ranges.iter().all(|r| r.exact)).count(),
        shard: None,
        cubes,
        ..first
    })
}

/// Verify a policy on the whole grid and time it.
pub fn verify_policy(
    policy: &crate::policy::PolicyFile,
    grid: &Grid,
    method: Method,
    progress: &(dyn Fn() + Sync),
) -> GridReport {
    verify_policy_shard(policy, grid, None, method, progress)
}

/// Verify a policy on one shard of the grid (all of it for `None`) and time it.
pub fn verify_policy_shard(
    policy: &crate::policy::PolicyFile,
    grid: &Grid,
    shard: Option<Shard>,
    method: Method,
    progress: &(dyn Fn() + Sync),
) -> GridReport {
    let t = std::time::Instant::now();
    let range = shard.map_or(0..grid.len(), |s| s.start..s.end);
    let cubes = match &policy.net {
        crate::policy::PolicyNet::Tree(tree) => range
            .into_par_iter()
            .map(|i| {
                let cube = super::tree_sets::tree_cube(tree, &policy.action_space, &grid.cube(i), i);
                progress();
                cube
            })
            .collect(),
        _ => {
            let net = policy.relu_net().expect("a network policy");
            verify_grid(&net, &policy.action_space, grid, range, method, progress)
        }
    };
    let seconds = t.elapsed().as_secs_f64();
    GridReport {
        env: policy.env.clone(),
        policy_kind: policy.kind,
        method: match (&policy.net, method) {
            (crate::policy::PolicyNet::Tree(_), _) => {
                "exact (decision tree: the leaves each cube reaches, by interval narrowing and LP)".to_string()
            }
            (_, m) => method_name(m),
        },
        grid: grid.clone(),
        seconds,
        exact_cubes: cubes.iter().filter(|c| c.ranges.iter().all(|r| r.exact)).count(),
        shard,
        cubes,
    }
}

/// How a report names its method.
fn method_name(method: Method) -> String {
    match method {
        Method::Random { samples } => format!("random ({samples} samples)"),
        Method::BayesOpt(o) => format!(
            "bayesopt ({} evaluations per extreme, {} initial, {:?} kernel, {} candidates)",
            o.budget, o.initial, o.kernel, o.candidates
        ),
        Method::Exact(o) => {
            format!(
                "exact (tol {:e} + {:e} rel, {} boxes per extreme, {})",
                o.abs_tol,
                o.rel_tol,
                o.max_boxes,
                if o.relu_split { "ReLU branch and bound" } else { "input splitting only" }
            )
        }
    }
}

impl GridReport {
    /// Read a `verify.json`.
    pub fn load(path: &std::path::Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: not a verify.json report: {e}", path.display()))
    }

    /// Write as JSON, atomically.
    pub fn save(&self, path: &std::path::Path) -> std::io::Result<()> {
        crate::atomic_file::write_atomic(path, serde_json::to_string(self).expect("report serializes").as_bytes())
    }
}
