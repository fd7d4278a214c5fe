//! Replays Gymnasium-recorded episodes (tests/fixtures/make_gym_fixtures.py) through
//! set_state + step and checks every step: observations within 1e-6, internal state and
//! rewards within 1e-9, terminated/truncated identical.

use magnets::envs::{make, Action};
use serde_json::Value;

const OBS_TOL: f64 = 1e-6;
const STATE_TOL: f64 = 1e-9;
const REWARD_TOL: f64 = 1e-9;

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().expect("array").iter().map(|x| x.as_f64().expect("number")).collect()
}

fn assert_close(what: &str, ours: &[f64], theirs: &[f64], tol: f64, ctx: &str) {
    assert_eq!(ours.len(), theirs.len(), "{ctx}: {what} length");
    for (k, (a, b)) in ours.iter().zip(theirs).enumerate() {
        assert!(
            (a - b).abs() <= tol,
            "{ctx}: {what}[{k}] ours {a} vs Gymnasium {b} (|diff| {} > {tol})",
            (a - b).abs()
        );
    }
}

fn replay(env_id: &str) {
    let path = format!("{}/tests/fixtures/gym_{env_id}.json", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let data: Value = serde_json::from_str(&text).expect("fixture JSON");
    let episodes = data["episodes"].as_array().expect("episodes");
    assert!(!episodes.is_empty());
    let mut env = make(env_id).expect("registered");
    let (mut steps, mut terminations, mut truncations) = (0, 0, 0);
    for (e, ep) in episodes.iter().enumerate() {
        let obs = env.set_state(&floats(&ep["initial_state"])).expect("set_state");
        let obs: Vec<f64> = obs.iter().map(|v| *v as f64).collect();
        assert_close("initial obs", &obs, &floats(&ep["initial_obs"]), OBS_TOL, &format!("{env_id} episode {e}"));
        let actions = ep["actions"].as_array().expect("actions");
        let recorded = ep["steps"].as_array().expect("steps");
        assert_eq!(actions.len(), recorded.len());
        for (t, (a, want)) in actions.iter().zip(recorded).enumerate() {
            let ctx = format!("{env_id} episode {e} step {t}");
            let continuous: Vec<f32>;
            let action = if a.is_array() {
                continuous = floats(a).iter().map(|v| *v as f32).collect();
                Action::Continuous(&continuous)
            } else {
                Action::Discrete(a.as_i64().expect("integer action"))
            };
            let got = env.step(action).unwrap_or_else(|err| panic!("{ctx}: {err}"));
            let obs: Vec<f64> = got.obs.iter().map(|v| *v as f64).collect();
            assert_close("obs", &obs, &floats(&want["obs"]), OBS_TOL, &ctx);
            assert_close("state", &env.state(), &floats(&want["state"]), STATE_TOL, &ctx);
            assert_close("reward", &[got.reward], &[want["reward"].as_f64().unwrap()], REWARD_TOL, &ctx);
            assert_eq!(got.terminated, want["terminated"].as_bool().unwrap(), "{ctx}: terminated");
            assert_eq!(got.truncated, want["truncated"].as_bool().unwrap(), "{ctx}: truncated");
            steps += 1;
            terminations += got.terminated as usize;
            truncations += got.truncated as usize;
        }
    }
    eprintln!(
        "{env_id}: {} episodes, {steps} steps match ({terminations} terminated, {truncations} truncated)",
        episodes.len()
    );
}

#[test]
fn cartpole_matches_gymnasium() {
    replay("CartPole-v1");
}

#[test]
fn mountain_car_matches_gymnasium() {
    replay("MountainCar-v0");
}

#[test]
fn mountain_car_continuous_matches_gymnasium() {
    replay("MountainCarContinuous-v0");
}

#[test]
fn acrobot_matches_gymnasium() {
    replay("Acrobot-v1");
}

#[test]
fn pendulum_matches_gymnasium() {
    replay("Pendulum-v1");
}
