//! LunarLander on rapier2d against Gymnasium's Box2D LunarLander: Gymnasium's heuristic
//! controller over seeds 0-499 on both (the reference numbers come from
//! `tests/fixtures/make_lunar_fixtures.py`), and the env's contract: reset determinism,
//! observations inside the space, crash and out-of-bounds termination, leg contacts, the
//! continuous dead-band, wind.

use magnets::envs::{self, Action, Env, LunarLander, LunarLanderOptions, TimeLimited};
use magnets::policy::evaluate_heuristic;
use serde_json::Value;

fn fixture() -> Value {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/gym_lunar_heuristic.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn compare(id: &str, key: &str) {
    let gym = &fixture()[key];
    let r = evaluate_heuristic(id, 500, 0).unwrap();
    let share = r.returns.iter().filter(|x| **x >= 200.0).count() as f64 / r.returns.len() as f64;
    let (g_mean, g_share, g_len) = (
        gym["mean_return"].as_f64().unwrap(),
        gym["share_ge_200"].as_f64().unwrap(),
        gym["mean_length"].as_f64().unwrap(),
    );
    eprintln!(
        "{id}: ours mean {:.2} (>=200: {:.3}, length {:.1}); Gymnasium/Box2D mean {g_mean:.2} (>=200: {g_share:.3}, length {g_len:.1})",
        r.mean, share, r.mean_length
    );
    assert!((r.mean - g_mean).abs() <= 15.0, "{id}: mean return {} vs Gymnasium's {g_mean}", r.mean);
    assert!((share - g_share).abs() <= 0.10, "{id}: share >= 200 {share} vs Gymnasium's {g_share}");
    assert!((r.mean_length / g_len - 1.0).abs() <= 0.15, "{id}: mean length {} vs Gymnasium's {g_len}", r.mean_length);
}

#[test]
fn heuristic_discrete_matches_gymnasium_over_500_seeds() {
    compare("LunarLander-v3", "discrete_heuristic");
}

#[test]
fn heuristic_continuous_matches_gymnasium_over_500_seeds() {
    compare("LunarLanderContinuous-v3", "continuous_heuristic");
}

fn rollout(env: &mut dyn Env, seed: u64, actions: &dyn Fn(usize) -> Vec<f32>, steps: usize) -> Vec<Vec<f32>> {
    let mut out = vec![env.reset(Some(seed))];
    for t in 0..steps {
        let a = actions(t);
        let step =
            if a.len() == 1 { env.step(Action::Discrete(a[0] as i64)) } else { env.step(Action::Continuous(&a)) };
        let step = step.unwrap();
        out.push(step.obs);
        if step.terminated || step.truncated {
            break;
        }
    }
    out
}

#[test]
fn reset_is_deterministic_per_seed_and_observations_stay_in_the_space() {
    let mut e = envs::make("lunarlander").unwrap();
    let space = e.spec().observation_space.clone();
    let acts = |t: usize| vec![(t % 4) as f32];
    let a = rollout(e.as_mut(), 7, &acts, 300);
    let b = rollout(e.as_mut(), 7, &acts, 300);
    assert_eq!(a, b, "same seed, same episode");
    let c = rollout(e.as_mut(), 8, &acts, 300);
    assert_ne!(a[0], c[0], "another seed, another start");
    // Gymnasium's Box2D env stays inside its declared space on every step of this action
    // pattern over seeds 0-199 (0 of 18,575 steps, `fixed_pattern` in the fixture); so must ours
    let box2d = &fixture()["fixed_pattern"];
    assert_eq!(box2d["outside_space"].as_u64(), Some(0));
    let (mut outside, mut total) = (0, 0);
    for seed in 0..200 {
        let obs = rollout(e.as_mut(), seed, &|t| vec![((t * 7 + seed as usize) % 4) as f32], 1000);
        for o in &obs {
            total += 1;
            if !space.contains(o) {
                outside += 1;
                eprintln!("seed {seed}: outside the space: {o:?}");
            }
        }
    }
    eprintln!("{total} observations, {} steps ({} in Box2D), {outside} outside the space", total - 200, box2d["steps"]);
    assert_eq!(outside, 0, "{outside} of {total} observations outside the space");
}

fn drops() -> Value {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/gym_lunar_drops.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

#[test]
fn drops_follow_box2d_step_for_step() {
    // Box2D's trajectories (tests/fixtures/make_lunar_drops.py): the lander put above the
    // helipad, engines off, until it crashes or comes to rest. Ours from the same state:
    // the same free flight, the same first touchdown, the same ending.
    let mut e = envs::make("lunarlander").unwrap();
    let mut obs = vec![0.0; 8];
    let mut same_touchdown = 0;
    let cases = drops()["cases"].as_array().unwrap().clone();
    for case in &cases {
        let name = case["start"].to_string();
        let steps = case["steps"].as_array().unwrap();
        e.reset(Some(0));
        e.set_state_into(&floats(&case["state"]), &mut obs).unwrap();
        let touched = |o: &[f64]| o[6] > 0.0 || o[7] > 0.0;
        let box2d_touchdown = steps.iter().position(|s| touched(&floats(&s["obs"]))).unwrap();
        let (mut touchdown, mut end) = (None, None);
        for t in 0..1000 {
            let s = e.step(Action::Discrete(0)).unwrap();
            let ours: Vec<f64> = s.obs.iter().map(|v| *v as f64).collect();
            if t < box2d_touchdown && !touched(&ours) {
                // the flight: Box2D's integrator (one symplectic Euler step); angular velocity
                // is allowed 1e-2 for Box2D's own drift (its legs rest on their limits within a
                // 0.005 rad slop, one leg deeper than the other)
                let box2d = floats(&steps[t]["obs"]);
                for k in 0..6 {
                    let tol = if k == 5 { 1e-2 } else { 2e-3 };
                    assert!(
                        (ours[k] - box2d[k]).abs() <= tol,
                        "{name}: step {t} obs[{k}] {} vs Box2D {}",
                        ours[k],
                        box2d[k]
                    );
                }
            }
            if touchdown.is_none() && touched(&ours) {
                touchdown = Some(t);
            }
            if s.terminated || s.truncated {
                end = Some((t, s.reward));
                break;
            }
        }
        let (touchdown, (end, reward)) = (touchdown.expect("touched down"), end.expect("the episode ended"));
        let (box2d_end, box2d_reward) = (steps.len() - 1, steps.last().unwrap()["reward"].as_f64().unwrap());
        eprintln!("{name}: touchdown {touchdown} (Box2D {box2d_touchdown}), end {end} {reward} (Box2D {box2d_end} {box2d_reward})");
        assert!(touchdown.abs_diff(box2d_touchdown) <= 1, "{name}: touchdown at {touchdown}, Box2D {box2d_touchdown}");
        same_touchdown += (touchdown == box2d_touchdown) as usize;
        assert_eq!(reward, box2d_reward, "{name}: ended with {reward}, Box2D with {box2d_reward}");
        // crashes within a few steps (after touchdown the contacts differ in detail); coming to
        // rest within a quarter of Box2D's time
        let slack = if reward < 0.0 { 5 } else { box2d_end / 4 };
        assert!(end.abs_diff(box2d_end) <= slack, "{name}: ended at step {end}, Box2D at {box2d_end}");
    }
    assert!(same_touchdown * 3 >= cases.len() * 2, "touchdown on Box2D's step in {same_touchdown} of {}", cases.len());
}

#[test]
fn set_state_restores_the_lander_with_its_legs_on_their_hinges() {
    let mut a = envs::make("lunarlander").unwrap();
    let mut b = envs::make("lunarlander").unwrap();
    let (mut oa, mut ob) = (vec![0.0; 8], vec![0.0; 8]);
    a.reset(Some(3));
    // legs turned off their limits: the motors swing them back during the next steps
    let mut s = a.state();
    s[8] += 0.3;
    s[14] -= 0.2;
    a.set_state_into(&s, &mut oa).unwrap();
    for _ in 0..5 {
        a.step(Action::Discrete(0)).unwrap();
    }
    let mid = a.state();
    b.reset(Some(9));
    b.set_state_into(&mid, &mut ob).unwrap();
    let back = b.state();
    for (k, (x, y)) in mid.iter().zip(&back).enumerate() {
        assert!((x - y).abs() <= 1e-5 * (1.0 + x.abs()), "state[{k}]: {x} set, {y} read back");
    }
    // the same flight from there, legs still swinging (noop: no engine dispersion drawn into play)
    for t in 0..30 {
        let (sa, sb) = (a.step(Action::Discrete(0)).unwrap(), b.step(Action::Discrete(0)).unwrap());
        for k in 0..8 {
            assert!((sa.obs[k] - sb.obs[k]).abs() <= 1e-5, "step {t} obs[{k}]: {} vs {}", sa.obs[k], sb.obs[k]);
        }
    }
    // a leg given off its hinge is hung back on it (its angle is kept)
    let mut off = mid.clone();
    off[6] += 0.5;
    b.set_state_into(&off, &mut ob).unwrap();
    let hung = b.state();
    assert!((hung[6] - mid[6]).abs() < 1e-5 && (hung[8] - mid[8]).abs() < 1e-5, "{} {}", hung[6], mid[6]);
}

#[test]
fn a_free_fall_crashes_and_flying_off_the_side_ends_the_episode() {
    let mut e = envs::make("lunarlander").unwrap();
    // no engine: the hull hits the moon
    e.reset(Some(1));
    let mut last = None;
    for _ in 0..1000 {
        let s = e.step(Action::Discrete(0)).unwrap();
        if s.terminated {
            last = Some(s);
            break;
        }
    }
    let s = last.expect("a free fall ends");
    assert_eq!(s.reward, -100.0);
    // high up near the right edge, flying right: the next steps leave the viewport, |x| >= 1
    e.reset(Some(2));
    let mut state = e.state();
    let mut obs = vec![0.0; 8];
    for (k, dx) in [(0usize, 0.0), (6, 0.667), (12, -0.667)] {
        state[k] = 19.8 + dx; // hull and legs (x of each body)
        state[k + 1] = 10.0;
        state[k + 3] = 5.0; // vx, m/s
    }
    e.set_state_into(&state, &mut obs).unwrap();
    for _ in 0..10 {
        let s = e.step(Action::Discrete(0)).unwrap();
        if s.terminated {
            assert_eq!(s.reward, -100.0);
            assert!(s.obs[0] >= 1.0, "ended inside the viewport at {:?}", s.obs);
            return;
        }
    }
    panic!("flying off the right edge never ended the episode");
}

#[test]
fn legs_touch_down_before_the_hull_in_a_heuristic_landing() {
    // the heuristic lands 89 % of Box2D's episodes (tests/fixtures/gym_lunar_heuristic.json):
    // take the first of seeds 0.. that it lands, and watch the legs on the way down
    let mut e = envs::make("lunarlander").unwrap();
    let mut out = [0.0f32; 2];
    for seed in 0..20 {
        let mut obs = e.reset(Some(seed));
        let mut seen = [false; 2];
        let mut landed = false;
        for _ in 0..1000 {
            let a = e.heuristic_action(&obs, &mut out).unwrap().expect("a discrete action");
            let s = e.step(Action::Discrete(a)).unwrap();
            obs = s.obs;
            for k in 0..2 {
                assert!(obs[6 + k] == 0.0 || obs[6 + k] == 1.0);
                seen[k] |= obs[6 + k] == 1.0;
            }
            if s.terminated || s.truncated {
                landed = s.reward == 100.0;
                break;
            }
        }
        if landed {
            assert_eq!(seen, [true, true], "seed {seed}: both legs reported ground contact before resting");
            // high above the ground, no contact
            let fresh = e.reset(Some(seed));
            assert_eq!(&fresh[6..], &[0.0, 0.0]);
            return;
        }
    }
    panic!("the heuristic landed none of seeds 0..20");
}

#[test]
fn continuous_side_engines_are_dead_below_half_throttle() {
    let mut e = envs::make("lunarlander-continuous").unwrap();
    let quiet = rollout(e.as_mut(), 4, &|_| vec![-1.0, 0.0], 40);
    let deadband = rollout(e.as_mut(), 4, &|t| vec![-1.0, if t % 2 == 0 { 0.49 } else { -0.49 }], 40);
    assert_eq!(quiet, deadband, "|lateral| < 0.5 fires nothing");
    let fired = rollout(e.as_mut(), 4, &|_| vec![-1.0, 0.6], 40);
    assert_ne!(quiet[10], fired[10], "|lateral| > 0.5 fires a side engine");
    // main engine only above 0: -0.5 and -1 are the same (off)
    let off = rollout(e.as_mut(), 4, &|_| vec![-0.5, 0.0], 40);
    assert_eq!(quiet, off);
}

#[test]
fn wind_changes_the_flight_and_no_wind_does_not() {
    // wind enabled with zero power draws the same random numbers as real wind, so the only
    // difference between the two is the wind itself
    let make = |power: f64| {
        TimeLimited::new(LunarLander::new(LunarLanderOptions {
            enable_wind: true,
            wind_power: power,
            turbulence_power: power / 10.0,
            ..Default::default()
        }))
    };
    let (mut calm, mut windy, mut calm2) = (make(0.0), make(15.0), make(0.0));
    let a = rollout(&mut calm, 5, &|_| vec![0.0], 60);
    let b = rollout(&mut windy, 5, &|_| vec![0.0], 60);
    let c = rollout(&mut calm2, 5, &|_| vec![0.0], 60);
    assert_eq!(a, c);
    let drift = (a[50][0] - b[50][0]).abs() + (a[50][4] - b[50][4]).abs();
    assert!(drift > 1e-3, "wind moved the lander by {drift}");
    assert!(LunarLanderOptions { gravity: -12.5, ..Default::default() }.validate().is_err());
    assert!(LunarLanderOptions { gravity: 0.0, ..Default::default() }.validate().is_err());
}

#[test]
fn options_are_set_from_the_id_or_the_config_and_named_by_the_spec() {
    let e = envs::make("lunarlander:enable_wind=true,gravity=-5").unwrap();
    let id = e.spec().id.clone();
    assert_eq!(id, "LunarLander-v3:gravity=-5,enable_wind=true");
    // the spec's id rebuilds the same env (a policy file records it)
    assert_eq!(envs::make(&id).unwrap().spec().id, id);
    assert_eq!(envs::make("LunarLander-v3:continuous=true").unwrap().spec().id, "LunarLanderContinuous-v3");
    for (bad, what) in [
        ("lunarlander:gravity=-20", "gravity must be between -12 and 0"),
        ("lunarlander:wind=3", "unknown option 'wind'"),
        ("lunarlander:enable_wind=yes", "not true or false"),
        ("cartpole:gravity=-5", "takes no options"),
    ] {
        let err = envs::make(bad).err().expect(bad).to_string();
        assert!(err.contains(what), "{bad}: {err}");
    }
    // `[env]` in a run config appends the options to the id
    let dir = std::env::temp_dir().join(format!("magnets-lloptions-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("wind.toml");
    std::fs::write(&f, "[env]\nenable_wind = true\nwind_power = 10.0\n").unwrap();
    let cfg = magnets::config::RunConfig::load("lunarlander", Some(&f)).unwrap();
    let id = cfg.env_id("lunarlander");
    assert_eq!(envs::make(&id).unwrap().spec().id, "LunarLander-v3:enable_wind=true,wind_power=10");
    let _ = std::fs::remove_dir_all(&dir);
}
