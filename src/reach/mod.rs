//! Closed-loop reachability: sound over-approximations of the states that env ∘ policy can
//! reach from every state of an initial box, step by step (`tube`, refined best-first over
//! the initial box in `search`), invariants for all time (`invariant`), and simulation of the
//! same loop for counterexamples (`simulate`).
//!
//! Soundness rests on three pieces: the env's step in interval arithmetic in the env's own
//! operation order with outward rounding (`crate::interval`; one file per env in
//! `envs/box_dynamics/`, found through the env's registry entry), the policy's possible
//! actions decided by the exact verifier with a bound on its f32 evaluation error
//! (`policy_sets`), and box bookkeeping that only ever takes hulls (`tube::merge`).

pub mod dynamics;
pub mod invariant;
pub mod policy_sets;
pub mod report;
pub mod search;
pub mod simulate;
pub mod tube;

pub use crate::interval::{Iv, IvBox};
pub use dynamics::{for_env, ActionSet, BoxDynamics, Termination};

use crate::verify::ExactOptions;

/// What is to be shown: every reachable state inside `safe` at every step from `safe_from` to
/// the horizon, and/or every branch inside `goal` within it (the episode may end there).
#[derive(Clone, Debug, Default)]
pub struct Property {
    pub safe: Option<IvBox>,
    /// The first step the safe set applies to (0: the initial box too).
    pub safe_from: usize,
    pub goal: Option<IvBox>,
}

impl Property {
    /// Whether the safe set applies at step `t`.
    pub fn safe_at(&self, t: usize) -> Option<&IvBox> {
        self.safe.as_ref().filter(|_| t >= self.safe_from)
    }
}

/// How the tube is computed.
#[derive(Clone, Debug)]
pub struct ReachSettings {
    /// The horizon in steps.
    pub steps: usize,
    /// Cells of one box per state dimension: boxes whose centres share a cell are merged into
    /// their hull, boxes wider than two cells are bisected, and splits choose the dimension
    /// widest relative to it.
    pub resolution: Vec<f64>,
    /// Bisections of a box where the policy's action is ambiguous (continuous: always).
    pub refine_depth: usize,
    /// Boxes one step of one initial box may hold before merging cells grow.
    pub max_boxes: usize,
    /// Pieces per dimension the initial box starts cut into.
    pub split: usize,
    /// Initial boxes the best-first refinement may reach in all.
    pub max_init_boxes: usize,
    /// Wall-clock budget of the refinement, in seconds.
    pub budget_s: f64,
    /// Boxes per step kept in the report (hulls of neighbours beyond that).
    pub report_boxes: usize,
    /// The exact verifier's settings for the policy's action sets.
    pub exact: ExactOptions,
    /// When every tube stops (set from `budget_s` when the refinement starts, if not given).
    pub deadline: Option<std::time::Instant>,
}

/// Parse a region `"lo:hi,lo:hi,..."` of `dims` dimensions; `inf`/`-inf` allowed where
/// `unbounded` (safe and goal sets), `name` labels errors (`--init`, `--safe`, `--goal`).
pub fn parse_region(text: &str, dims: usize, names: &[&str], name: &str, unbounded: bool) -> Result<IvBox, String> {
    let parts: Vec<&str> = text.split(',').collect();
    if parts.len() != dims {
        return Err(format!(
            "{name} '{text}' has {} dimensions, the state has {dims} ({})",
            parts.len(),
            names.join(", ")
        ));
    }
    parts
        .iter()
        .enumerate()
        .map(|(d, part)| {
            let (lo, hi) = part
                .split_once(':')
                .ok_or_else(|| format!("{name} dimension {d} ({}): '{part}' is not lo:hi", names[d]))?;
            let parse = |s: &str| {
                s.trim()
                    .parse::<f64>()
                    .map_err(|_| format!("{name} dimension {d} ({}): '{s}' is not a number", names[d]))
            };
            let (lo, hi) = (parse(lo)?, parse(hi)?);
            let finite = lo.is_finite() && hi.is_finite();
            if lo.is_nan() || hi.is_nan() || (!unbounded && !finite) {
                return Err(format!("{name} dimension {d} ({}): need finite numbers, got {lo}:{hi}", names[d]));
            }
            if lo > hi {
                return Err(format!("{name} dimension {d} ({}): lo {lo} is above hi {hi}", names[d]));
            }
            Ok(Iv::new(lo, hi))
        })
        .collect()
}
