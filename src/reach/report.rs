//! `reach.json`: the property, the answer, the tube step by step, a counterexample or an
//! invariant, and the settings. Interval ends are numbers, or `null` for an unbounded end.

use crate::interval::{Iv, IvBox};
use serde::{Deserialize, Serialize};

/// One interval as JSON: `[lo, hi]`, `null` for an infinite end.
pub type IvJson = [Option<f64>; 2];

/// A box as JSON.
pub fn box_json(b: &[Iv]) -> Vec<IvJson> {
    let end = |v: f64| v.is_finite().then_some(v);
    b.iter().map(|v| [end(v.lo), end(v.hi)]).collect()
}

/// A box from JSON (`null` ends unbounded).
pub fn box_from_json(b: &[IvJson]) -> IvBox {
    b.iter().map(|[lo, hi]| Iv::new(lo.unwrap_or(f64::NEG_INFINITY), hi.unwrap_or(f64::INFINITY))).collect()
}

/// The boxes of one step: together they hold every state reachable at step `t`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct StepBoxes {
    pub t: usize,
    pub boxes: Vec<Vec<IvJson>>,
}

/// A closed-loop trajectory that breaks the property (replayable: `env serve`'s `set_state`
/// then the policy's actions).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Counterexample {
    pub initial_state: Vec<f64>,
    /// The state after every step, `states[0]` the initial state.
    pub states: Vec<Vec<f64>>,
    /// The step at which the property breaks.
    pub step: usize,
    /// The actions the policy took (discrete index or continuous vector), one per step.
    pub actions: Vec<Vec<f64>>,
}

/// An invariant found for all time: the kept cells of a grid over `region`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct InvariantJson {
    pub region: Vec<IvJson>,
    pub cells_per_dim: usize,
    pub cells_total: usize,
    /// Whether the kept cells hold the initial box (the proof for all time).
    pub holds: bool,
    /// The kept cells: their union B is mapped into itself by one closed-loop step.
    pub boxes: Vec<Vec<IvJson>>,
    pub seconds: f64,
}

/// What `reach.json` holds.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ReachReport {
    pub env: String,
    pub policy: String,
    pub init: Vec<IvJson>,
    pub safe: Option<Vec<IvJson>>,
    /// The first step the safe set applies to (0: every step).
    #[serde(default)]
    pub safe_from: usize,
    pub goal: Option<Vec<IvJson>>,
    /// `proved`, `falsified` or `unknown`.
    pub answer: String,
    /// Safety: steps proved inside the safe set (the horizon when proved; the time limit for an
    /// invariant). Goal only: the step by which every branch is inside the goal (0 if not proved).
    pub proved_steps: usize,
    /// The step by which every branch was proved inside the goal.
    pub goal_reached_by: Option<usize>,
    /// Unknown: the step where the over-approximation failed, and how.
    pub failed_step: Option<usize>,
    pub failure: Option<String>,
    pub steps: Vec<StepBoxes>,
    pub counterexample: Option<Counterexample>,
    pub invariant: Option<InvariantJson>,
    /// Pieces of the initial box in the final refinement, boxes stepped in all, and the most
    /// boxes one piece's step held.
    pub init_pieces: usize,
    pub box_steps: u64,
    pub peak_boxes: usize,
    pub seconds: f64,
    /// The settings the run used (what repeats it: the env's `[reach]` with the flags applied)
    /// and the seed of its simulated initial states.
    pub settings: crate::config::ReachConfig,
    pub seed: u64,
}

impl ReachReport {
    /// Read a `reach.json`.
    pub fn load(path: &std::path::Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: not a reach.json report: {e}", path.display()))
    }
    /// Write as JSON, atomically.
    pub fn save(&self, path: &std::path::Path) -> std::io::Result<()> {
        crate::atomic_file::write_atomic(path, serde_json::to_string(self).expect("report serializes").as_bytes())
    }
    /// One line: the answer and what backs it.
    pub fn summary(&self) -> String {
        let what = match (&self.safe, &self.goal) {
            (Some(_), Some(_)) => "safe set and goal",
            (Some(_), None) => "safe set",
            _ => "goal",
        };
        let what = match self.safe_from {
            0 => what.to_string(),
            t => format!("{what} (safe from step {t})"),
        };
        let detail = match self.answer.as_str() {
            "proved" if self.invariant.as_ref().is_some_and(|i| i.holds) => {
                format!("for all time (an invariant of {} cells)", self.invariant.as_ref().map_or(0, |i| i.boxes.len()))
            }
            "proved" => match self.goal_reached_by {
                Some(g) if self.safe.is_none() => format!("every branch inside the goal by step {g}"),
                Some(g) => format!("{} steps, every branch inside the goal by step {g}", self.proved_steps),
                None => format!("{} steps", self.proved_steps),
            },
            "falsified" => match &self.counterexample {
                Some(c) => format!("from {:?}, breaks at step {}", c.initial_state, c.step),
                None => String::new(),
            },
            _ => format!(
                "proved for {} steps; the over-approximation failed at step {}",
                self.proved_steps,
                self.failed_step.map_or("?".into(), |s| s.to_string())
            ),
        };
        format!("{} {}: {what} {} — {detail} ({:.2} s)", self.env, self.policy, self.answer, self.seconds)
    }
}
