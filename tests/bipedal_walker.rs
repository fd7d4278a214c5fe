//! BipedalWalker on rapier2d against Gymnasium's Box2D BipedalWalker (the reference numbers
//! come from `tests/fixtures/make_bipedal_fixtures.py`): the terrain of a seed vertex for
//! vertex, the start, drops from set states step by step until touchdown, fixed actions on the
//! start pad until the walker falls, Gymnasium's scripted walker and uniform-random actions
//! over 300 seeds as statistics; and the env's contract.

use magnets::envs::bipedal_walker::WalkerHeuristic;
use magnets::envs::{self, Action, BipedalWalker, Env, TimeLimited};
use serde_json::Value;

fn fixture() -> Value {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/gym_bipedal.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

/// A box as a sorted list of its corners (Box2D reorders a polygon's vertices).
fn corners(b: &[[f32; 2]]) -> Vec<[u32; 2]> {
    let mut c: Vec<[u32; 2]> = b.iter().map(|p| [p[0].to_bits(), p[1].to_bits()]).collect();
    c.sort_unstable();
    c
}

#[test]
fn terrain_is_box2ds_vertex_for_vertex() {
    let fx = fixture();
    for (key, hardcore) in [("normal", false), ("hardcore", true)] {
        let mut env = TimeLimited::new(BipedalWalker::new(hardcore));
        for (seed, theirs) in fx["terrain"][key].as_array().unwrap().iter().enumerate() {
            env.reset(Some(seed as u64));
            let ours = env.dynamics().terrain();
            let y: Vec<f32> = floats(&theirs["y"]).iter().map(|v| *v as f32).collect();
            assert_eq!(ours.y, y, "{key} seed {seed}: surface heights");
            let mut b2: Vec<Vec<[u32; 2]>> = theirs["boxes"]
                .as_array()
                .unwrap()
                .iter()
                .map(|b| {
                    corners(
                        &b.as_array()
                            .unwrap()
                            .iter()
                            .map(|p| {
                                let p = floats(p);
                                [p[0] as f32, p[1] as f32]
                            })
                            .collect::<Vec<_>>(),
                    )
                })
                .collect();
            let mut mine: Vec<Vec<[u32; 2]>> = ours.boxes.iter().map(|b| corners(b)).collect();
            b2.sort();
            mine.sort();
            assert_eq!(mine, b2, "{key} seed {seed}: stumps, pits and stairs");
            assert_eq!(hardcore, !mine.is_empty(), "{key}: obstacles only in hardcore");
        }
    }
}

#[test]
fn the_first_observation_is_box2ds_after_its_first_step() {
    // Box2D's walker once its solver has assembled it (reset and one zero action, seeds 0-99)
    // against ours after reset: joints within 0.02 rad (Box2D's spread across seeds: 0.004),
    // hull within 0.01, joint speeds within 0.06 of their scale, lidar within 0.01. The contact flags are left out: Box2D's still
    // hold the contacts of the feet it started pressed into the ground.
    let fx = fixture();
    let mut e = envs::make("bipedalwalker").unwrap();
    for (seed, theirs) in fx["start"]["obs"].as_array().unwrap().iter().enumerate() {
        let ours = e.reset(Some(seed as u64));
        let theirs = floats(theirs);
        for k in (0..24).filter(|k| *k != 8 && *k != 13) {
            let tol = match k {
                5 | 7 | 10 | 12 => 0.06,
                4 | 6 | 9 | 11 => 0.02,
                _ => 0.01,
            };
            assert!(
                (ours[k] as f64 - theirs[k]).abs() <= tol,
                "seed {seed} obs[{k}]: {} vs Box2D {}",
                ours[k],
                theirs[k]
            );
        }
    }
}

/// How far the hull's observed angle, angular velocity, vx and vy, and the joint angles may
/// stray from Box2D's in the air while the motors drive the legs (passive drops: 1e-3).
/// Measured worst: 0.032, 0.031, 0.013, 0.018 (drops 7 and 3, legs driven into their limits,
/// which Box2D's position solver holds within its slop and rapier's substeps at their stops).
const TOL_HULL: [f64; 4] = [0.07, 0.035, 0.02, 0.02];
const TOL_JOINT: f64 = 0.2;

#[test]
fn drops_follow_box2d_step_for_step_until_touchdown() {
    // the walker put above the start pad (8 poses, fixed motor actions); with the motors off
    // it falls as Box2D's does (within 1e-3; touchdown on Box2D's step or one off); with them
    // driving the legs into their limits within `TOL_HULL` and `TOL_JOINT` (Box2D's joints
    // drift by a few mrad a step under its position solver and stop anywhere within its 2°
    // slop past a limit, where rapier's stop at it), touchdown within two steps
    let mut e = envs::make("bipedalwalker").unwrap();
    let mut obs = vec![0.0; 24];
    let touched = |o: &[f64]| o[8] > 0.0 || o[13] > 0.0;
    let mut failures = Vec::new();
    for (n, case) in fixture()["drops"].as_array().unwrap().iter().enumerate() {
        let steps = case["steps"].as_array().unwrap();
        let action: Vec<f32> = floats(&case["action"]).iter().map(|v| *v as f32).collect();
        e.reset(Some(0));
        e.set_state_into(&floats(&case["state"]), &mut obs).unwrap();
        let box2d_touchdown = steps.iter().position(|s| touched(&floats(&s["obs"]))).unwrap();
        let passive = action.iter().all(|a| *a == 0.0);
        let mut touchdown = None;
        let mut worst = [0.0f64; 24];
        for (t, step) in steps.iter().enumerate().take(box2d_touchdown + 6) {
            let s = e.step(Action::Continuous(&action)).unwrap();
            let ours: Vec<f64> = s.obs.iter().map(|v| *v as f64).collect();
            let box2d = floats(&step["obs"]);
            if t < box2d_touchdown {
                for k in [0, 1, 2, 3, 4, 6, 9, 11] {
                    worst[k] = worst[k].max((ours[k] - box2d[k]).abs());
                }
            }
            if touchdown.is_none() && touched(&ours) {
                touchdown = Some(t);
            }
        }
        let touchdown = touchdown.expect("touched down");
        eprintln!(
            "drop {n}: touchdown at step {touchdown} (Box2D {box2d_touchdown}), worst differences in the air {:.4?}",
            &worst[..14]
        );
        for k in [0, 1, 2, 3, 4, 6, 9, 11] {
            let tol = match (passive, k < 4) {
                (true, _) => 1e-3,
                (false, true) => TOL_HULL[k],
                (false, false) => TOL_JOINT,
            };
            failures.extend(
                (worst[k] > tol).then(|| format!("drop {n}: obs[{k}] off Box2D by {:.4} in the air", worst[k])),
            );
        }
        let slack = if passive { 1 } else { 2 };
        assert!(
            touchdown.abs_diff(box2d_touchdown) <= slack,
            "drop {n}: touchdown {touchdown}, Box2D {box2d_touchdown}"
        );
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The fixed action whose fall is not Box2D's: knees folded against their stops and hips against
/// theirs, Box2D's walker kneels and then slides forward on a knee at the friction limit (the
/// lower leg's tangent impulse at μ = 0.71 for 50 steps) until its hull tips onto the ground at
/// step 108; rapier's kneels the same way within 3 cm but stops sliding and stays up. Its
/// height is still held to Box2D's.
const KNEELING: [f32; 4] = [0.0, -0.3, 0.0, -0.3];

#[test]
fn fixed_actions_on_the_pad_fall_when_box2ds_do() {
    // from the start, four constant actions for up to 120 steps: the hull's height within 10 cm
    // of Box2D's for 40 steps, and the walker falls within 8 steps of Box2D's fall (or not at
    // all), the kneeling walker excepted (above)
    let mut e = envs::make("bipedalwalker").unwrap();
    for case in fixture()["loads"].as_array().unwrap() {
        let action: Vec<f32> = floats(&case["action"]).iter().map(|v| *v as f32).collect();
        let box2d_y = floats(&case["hull_y"]);
        e.reset(Some(0));
        let mut fell = None;
        let mut worst: f64 = 0.0;
        for t in 0..120 {
            let s = e.step(Action::Continuous(&action)).unwrap();
            if t < 40 {
                worst = worst.max((e.state()[1] - box2d_y[t]).abs());
            }
            if s.terminated {
                fell = Some(t as u64);
                break;
            }
        }
        let theirs = case["fell_at"].as_u64();
        eprintln!("{action:?}: fell at {fell:?} (Box2D {theirs:?}); hull height off Box2D's by {worst:.3} m at most in 40 steps");
        assert!(worst <= 0.1, "{action:?}: hull height off Box2D's by {worst} m");
        if action == KNEELING {
            assert_eq!((fell, theirs), (None, Some(108)), "the kneeling walker's known difference changed");
            continue;
        }
        match (fell, theirs) {
            (Some(a), Some(b)) => assert!(a.abs_diff(b) <= 8, "{action:?}: fell at {a}, Box2D at {b}"),
            (a, b) => assert_eq!(a, b, "{action:?}: fell at {a:?}, Box2D {b:?}"),
        }
    }
}

/// Statistics of one policy over seeds: mean return, share of falls, mean length, mean final x.
#[derive(Debug)]
struct Stats {
    mean_return: f64,
    share_fall: f64,
    mean_length: f64,
    mean_final_x: f64,
}

/// Episodes from seeds `seeds` driven by Gymnasium's scripted walker or by uniform-random
/// actions (from a stream of their own: the statistics, not the draws, are compared).
fn run(id: &str, heuristic: bool, seeds: std::ops::Range<u64>) -> Stats {
    use rand::{RngExt, SeedableRng};
    use rayon::prelude::*;
    let per_seed: Vec<(f64, bool, u32, f64)> = seeds
        .into_par_iter()
        .map(|seed| {
            let mut e = envs::make(id).unwrap();
            let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
            let mut h = WalkerHeuristic::default();
            let mut obs = e.reset(Some(seed));
            let mut a = vec![0.0f32; 4];
            let (mut ret, mut len) = (0.0, 0u32);
            loop {
                if heuristic {
                    h.act(&obs, &mut a);
                } else {
                    a.iter_mut().for_each(|v| *v = rng.random_range(-1.0..1.0));
                }
                let s = e.step(Action::Continuous(&a)).unwrap();
                ret += s.reward;
                len += 1;
                obs = s.obs;
                if s.terminated || s.truncated {
                    return (ret, s.terminated && s.reward == -100.0, len, e.state()[0]);
                }
            }
        })
        .collect();
    let n = per_seed.len() as f64;
    Stats {
        mean_return: per_seed.iter().map(|r| r.0).sum::<f64>() / n,
        share_fall: per_seed.iter().filter(|r| r.1).count() as f64 / n,
        mean_length: per_seed.iter().map(|r| r.2 as f64).sum::<f64>() / n,
        mean_final_x: per_seed.iter().map(|r| r.3).sum::<f64>() / n,
    }
}

/// Our statistics over seeds 0-299 and Box2D's, printed side by side.
fn compare(key: &str, id: &str, heuristic: bool) -> (Stats, Stats) {
    let g = &fixture()[key];
    let theirs = Stats {
        mean_return: g["mean_return"].as_f64().unwrap(),
        share_fall: g["share_fall"].as_f64().unwrap(),
        mean_length: g["mean_length"].as_f64().unwrap(),
        mean_final_x: g["mean_final_x"].as_f64().unwrap(),
    };
    let ours = run(id, heuristic, 0..300);
    eprintln!(
        "{key}: ours {:.2}, falls {:.3}, length {:.1}, final x {:.2} | Box2D {:.2}, falls {:.3}, length {:.1}, final x {:.2}",
        ours.mean_return,
        ours.share_fall,
        ours.mean_length,
        ours.mean_final_x,
        theirs.mean_return,
        theirs.share_fall,
        theirs.mean_length,
        theirs.mean_final_x
    );
    (ours, theirs)
}

/// Bounds on how far our statistics may be from Box2D's: mean return, length and final x as
/// fractions of Box2D's, the share of falls in points.
struct Bounds {
    mean_return: f64,
    share_fall: f64,
    mean_length: f64,
    mean_final_x: f64,
}

/// The bar: 10 % (10 points for the share of falls).
const BAR: Bounds = Bounds { mean_return: 0.10, share_fall: 0.10, mean_length: 0.10, mean_final_x: 0.10 };

fn assert_close(key: &str, ours: &Stats, theirs: &Stats, b: &Bounds) {
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    let off = [
        ("mean return", rel(ours.mean_return, theirs.mean_return), b.mean_return),
        ("share of falls", (ours.share_fall - theirs.share_fall).abs(), b.share_fall),
        ("mean length", rel(ours.mean_length, theirs.mean_length), b.mean_length),
        ("mean final x", rel(ours.mean_final_x, theirs.mean_final_x), b.mean_final_x),
    ];
    for (what, off, bound) in off {
        assert!(off <= bound, "{key}: {what} off Box2D's by {off:.3} (bound {bound})");
    }
}

#[test]
fn random_actions_match_box2ds_statistics() {
    // normal terrain within the bar (measured: 4.1 %, 3.0 points, 2.9 %, 5.1 %);
    // hardcore's falls and final x within it, its return and length within 20 % (measured:
    // 14.4 %, 5.3 points, 18.5 %, 6.7 %)
    let (ours, theirs) = compare("normal_random", "bipedalwalker", false);
    assert_close("normal_random", &ours, &theirs, &BAR);
    let (ours, theirs) = compare("hardcore_random", "bipedalwalker-hardcore", false);
    assert_close("hardcore_random", &ours, &theirs, &Bounds { mean_return: 0.20, mean_length: 0.20, ..BAR });
}

#[test]
fn the_scripted_walker_walks_and_falls_as_on_box2d() {
    // Gymnasium's heuristic is fragile on Box2D itself (the same seeds give 100.68 / 78.0 % in
    // one Box2D world, 110.47 / 74.7 % with a fresh world per seed). Normal terrain: return,
    // falls and final x within the bar, the length within 15 % (measured: 6.5 %, 5.0
    // points, 13.3 %, 4.2 %); hardcore: falls and length within it, return and final x within
    // 20 % (measured: 18.5 %, 0.4 points, 6.1 %, 15.3 %)
    let (ours, theirs) = compare("normal_heuristic", "bipedalwalker", true);
    assert_close("normal_heuristic", &ours, &theirs, &Bounds { mean_length: 0.15, ..BAR });
    let (ours, theirs) = compare("hardcore_heuristic", "bipedalwalker-hardcore", true);
    assert_close("hardcore_heuristic", &ours, &theirs, &Bounds { mean_return: 0.20, mean_final_x: 0.20, ..BAR });
}

#[test]
fn the_env_contract_holds() {
    // reset is deterministic per seed; set_state restores the walker (state round trip);
    // options name the env; the time limits are Gymnasium's registered ones
    let mut e = envs::make("bipedalwalker").unwrap();
    let a = e.reset(Some(5));
    let b = e.reset(Some(5));
    assert_eq!(a, b);
    assert_ne!(a, e.reset(Some(6)));
    e.reset(Some(5));
    let act = [0.5f32, -0.3, -0.2, 0.8];
    for _ in 0..30 {
        e.step(Action::Continuous(&act)).unwrap();
    }
    let state = e.state();
    assert_eq!(state.len(), 14);
    let next = e.step(Action::Continuous(&act)).unwrap();
    let mut f = envs::make("bipedalwalker").unwrap();
    f.reset(Some(5));
    f.set_state(&state).unwrap();
    for (x, y) in f.state().iter().zip(&state) {
        assert!((x - y).abs() <= 1e-5, "state round trip: {:?} vs {state:?}", f.state());
    }
    // the replayed step from the restored state: on the ground rapier's solver starts without
    // the previous step's contact impulses (its warm start) and the feet sag for a step (up to
    // 0.11 of a joint speed's scale here, 0.04 of the hull's velocities); in the air (a drop's
    // pose, a few steps in) the replay is exact to 1e-5
    let replay = f.step(Action::Continuous(&act)).unwrap();
    for k in (0..24).filter(|k| *k != 8 && *k != 13) {
        assert!(
            (replay.obs[k] - next.obs[k]).abs() <= 0.15,
            "replayed step obs[{k}]: {} vs {}",
            replay.obs[k],
            next.obs[k]
        );
    }
    let drop = floats(&fixture()["drops"][5]["state"]);
    e.set_state(&drop).unwrap();
    for _ in 0..5 {
        e.step(Action::Continuous(&act)).unwrap();
    }
    let in_air = e.state();
    let next = e.step(Action::Continuous(&act)).unwrap();
    f.set_state(&in_air).unwrap();
    let replay = f.step(Action::Continuous(&act)).unwrap();
    for k in 0..24 {
        assert!(
            (replay.obs[k] - next.obs[k]).abs() <= 1e-5,
            "replayed step in the air obs[{k}]: {} vs {}",
            replay.obs[k],
            next.obs[k]
        );
    }
    assert!(e.step(Action::Continuous(&[0.0, 0.0])).is_err(), "four actions");
    for (id, spec_id, limit) in [
        ("bipedalwalker", "BipedalWalker-v3", 1600),
        ("bipedalwalker-hardcore", "BipedalWalkerHardcore-v3", 2000),
        ("BipedalWalker-v3:hardcore=true", "BipedalWalker-v3:hardcore=true", 1600),
    ] {
        let env = envs::make(id).unwrap();
        assert_eq!(env.spec().id, spec_id);
        assert_eq!(env.spec().max_episode_steps, Some(limit));
        assert_eq!(envs::make(spec_id).unwrap().spec().id, spec_id, "the id makes the same env");
    }
    assert!(envs::make("bipedalwalker:legs=3").is_err());
}

#[test]
fn the_scripted_walker_answers_as_gymnasiums() {
    // Gymnasium's BipedalWalkerHeuristics fed Box2D's observations (seed 0, 400 steps): the same
    // actions, its state machine switching gait on the same steps
    let fx = fixture();
    let mut h = WalkerHeuristic::default();
    let mut out = [0.0f32; 4];
    let trace = &fx["heuristic"];
    for (t, (obs, theirs)) in
        trace["obs"].as_array().unwrap().iter().zip(trace["actions"].as_array().unwrap()).enumerate()
    {
        let obs: Vec<f32> = floats(obs).iter().map(|v| *v as f32).collect();
        h.act(&obs, &mut out);
        for (k, (a, b)) in out.iter().zip(floats(theirs)).enumerate() {
            assert!((*a as f64 - b).abs() <= 1e-5, "step {t} action[{k}]: {a} vs Gymnasium's {b}");
        }
    }
}
