//! The closed loop simulated: the env itself driven by the policy runner from chosen initial
//! states, for counterexamples, for the trajectories drawn over the tube, and for tests.

use super::Property;
use crate::envs::{make, Action, EnvError};
use crate::interval::{box_contains, Iv};
use crate::policy::ActionOut;
use crate::policy::PolicyFile;
use crate::seeds;
use rand::RngExt;

/// One simulated episode: the state after every step (`states[0]` the initial state) and
/// whether it ended by the env's termination.
#[derive(Clone, Debug)]
pub struct Trajectory {
    pub states: Vec<Vec<f64>>,
    /// The action of every step (a discrete index as one value).
    pub actions: Vec<Vec<f64>>,
    pub terminated: bool,
}

/// Run `policy` on env `env_id` from `initial` for up to `steps` steps (fewer where the
/// episode ends).
pub fn simulate(policy: &PolicyFile, env_id: &str, initial: &[f64], steps: usize) -> Result<Trajectory, EnvError> {
    let mut env = make(env_id)?;
    let mut runner = policy.runner();
    let mut obs = env.set_state(initial)?;
    let mut states = vec![env.state()];
    let mut actions = Vec::new();
    let mut terminated = false;
    for _ in 0..steps {
        let o = match runner.act(&obs) {
            ActionOut::Discrete(a) => {
                actions.push(vec![a as f64]);
                env.step_into(Action::Discrete(a as i64), &mut obs)?
            }
            ActionOut::Continuous(v) => {
                actions.push(v.iter().map(|x| *x as f64).collect());
                env.step_into(Action::Continuous(v), &mut obs)?
            }
        };
        states.push(env.state());
        if o.terminated {
            terminated = true;
            break;
        }
        if o.truncated {
            break;
        }
    }
    Ok(Trajectory { states, actions, terminated })
}

/// `count` initial states of `init`: its corners (up to 64), its centre, then uniform samples.
pub fn initial_states(init: &[Iv], count: usize, seed: u64) -> Vec<Vec<f64>> {
    let d = init.len();
    let mut out: Vec<Vec<f64>> = Vec::with_capacity(count);
    out.push(init.iter().map(|v| v.mid()).collect());
    if d <= 6 {
        for mask in 0..(1usize << d) {
            out.push((0..d).map(|k| if mask >> k & 1 == 1 { init[k].hi } else { init[k].lo }).collect());
        }
    }
    let mut rng = seeds::stream(seed, seeds::REACH_SAMPLES);
    while out.len() < count {
        out.push(init.iter().map(|v| (v.lo + v.width() * rng.random::<f64>()).clamp(v.lo, v.hi)).collect());
    }
    out.truncate(count.max(1));
    out
}

/// The first step at which `traj` breaks `prop` within `steps` steps, if it does: a state
/// outside the safe set, or an episode that ends (or runs out of steps) outside the goal.
pub fn violation(traj: &Trajectory, prop: &Property, steps: usize) -> Option<usize> {
    for (t, s) in traj.states.iter().enumerate() {
        if prop.safe_at(t).is_some_and(|b| !box_contains(b, s)) {
            return Some(t);
        }
        if prop.goal.as_ref().is_some_and(|g| box_contains(g, s)) {
            return None;
        }
    }
    if prop.goal.is_some() {
        // ended outside the goal, or not there by the horizon
        let last = traj.states.len() - 1;
        return Some(if traj.terminated { last } else { steps.max(last) });
    }
    None
}

/// What simulations from many initial states showed.
#[derive(Clone, Debug)]
pub struct Simulated {
    /// The earliest-failing trajectory (its failing step), if any fails.
    pub failing: Option<(usize, Trajectory)>,
    /// The first `keep` trajectories (for drawing).
    pub kept: Vec<Trajectory>,
    /// The hull of every simulated state.
    pub hull: Vec<Iv>,
}

/// Simulate from every state of `starts` and check each trajectory against `prop`.
pub fn simulate_all(
    policy: &PolicyFile,
    env_id: &str,
    starts: &[Vec<f64>],
    prop: &Property,
    steps: usize,
    keep: usize,
) -> Result<Simulated, EnvError> {
    use rayon::prelude::*;
    let runs: Result<Vec<(Option<usize>, Vec<Iv>, Option<Trajectory>)>, EnvError> = starts
        .par_iter()
        .enumerate()
        .map(|(k, s)| {
            let traj = simulate(policy, env_id, s, steps)?;
            let bad = violation(&traj, prop, steps);
            let mut hull: Vec<Iv> = traj.states[0].iter().map(|v| Iv::point(*v)).collect();
            for st in &traj.states {
                for (h, v) in hull.iter_mut().zip(st) {
                    *h = h.hull(Iv::point(*v));
                }
            }
            let kept = (k < keep || bad.is_some()).then_some(traj);
            Ok((bad, hull, kept))
        })
        .collect();
    let runs = runs?;
    let mut hull = runs[0].1.clone();
    let (mut failing, mut kept): (Option<(usize, Trajectory)>, Vec<Trajectory>) = (None, Vec::new());
    // the earliest failure; among equals, the first start (a fixed answer whatever the threads)
    for (k, (bad, h, traj)) in runs.into_iter().enumerate() {
        hull = hull.iter().zip(&h).map(|(a, b)| a.hull(*b)).collect();
        if let (Some(t), Some(tr)) = (bad, &traj) {
            if failing.as_ref().is_none_or(|(f, _)| t < *f) {
                failing = Some((t, tr.clone()));
            }
        }
        if k < keep {
            kept.extend(traj);
        }
    }
    Ok(Simulated { failing, kept, hull })
}
