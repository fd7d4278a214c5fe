//! Closed-loop reachability held to independent references: every state of 10,000 simulated
//! trajectories (the env itself, driven by the policy runner) inside the reported tube; a
//! linear system's exact reachable set (matrix powers, computed here) inside the tube and
//! within a stated factor of it; a deliberately bad policy falsified with a trajectory that
//! fails when replayed through `env serve`; an invariant checked on sampled states; bad input.

use magnets::config::{ReachConfig, RunConfig};
use magnets::envs::{make, Action, Space};
use magnets::nn::{Dense, ReluNet};
use magnets::policy::{PolicyFile, PolicyKind, PolicyNet};
use magnets::progress::Silent;
use magnets::reach::dynamics::{ActionSet, BoxDynamics, Termination};
use magnets::reach::policy_sets::PolicySets;
use magnets::reach::report::{box_from_json, ReachReport};
use magnets::reach::search::refine;
use magnets::reach::{Iv, IvBox, Property, ReachSettings};
use magnets::stages::reach::{run, ReachOptions};
use rand::{RngExt, SeedableRng};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("magnets-reach-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn layer(w: Vec<Vec<f32>>, b: Vec<f32>, relu: bool) -> Dense {
    Dense::new(w, b, relu).unwrap()
}

/// A policy file of `env` with network `layers`.
fn policy(env: &str, layers: Vec<Dense>, dir: &Path) -> PathBuf {
    let spec = make(env).unwrap().spec().clone();
    let p = PolicyFile {
        env: spec.id.clone(),
        kind: PolicyKind::Imported,
        action_space: spec.action_space.clone(),
        layer_m: None,
        net: PolicyNet::Relu(ReluNet::new(layers).unwrap()),
        log_std: None,
        live_neurons: None,
    };
    let path = dir.join("policy.json");
    p.save(&path).unwrap();
    path
}

/// CartPole's balancing controller as a small ReLU network: push right when
/// 0.1 x + 0.5 x_dot + 10 theta + 2 theta_dot > 0 (the sign through two ReLU units, as a
/// MAGNets policy with two Layer-M neurons computes it).
fn cartpole_controller(dir: &Path) -> PathBuf {
    let k = vec![0.1, 0.5, 10.0, 2.0];
    let neg: Vec<f32> = k.iter().map(|v| -v).collect();
    policy(
        "CartPole-v1",
        vec![
            layer(vec![k, neg], vec![0.0, 0.0], true),
            layer(vec![vec![0.0, 1.0], vec![1.0, 0.0]], vec![0.0, 0.0], false),
        ],
        dir,
    )
}

fn defaults(env: &str) -> ReachConfig {
    RunConfig::load(env, None).unwrap().reach.expect("a [reach] section")
}

fn reach(env: &str, policy: &Path, cfg: &ReachConfig, dir: &Path) -> ReachReport {
    let opts = ReachOptions { env, policy, cfg, seed: 1, out_dir: dir };
    let done = run(&opts, &Silent).unwrap();
    assert!(done.png.exists(), "reach.png written");
    ReachReport::load(&done.json).unwrap()
}

/// Every state of simulations from `n` random initial states of the report's init box lies in
/// the boxes of its step, for every step the report has; returns the states checked.
fn assert_tube_holds_simulations(env: &str, policy_path: &Path, report: &ReachReport, n: usize) -> usize {
    let policy = PolicyFile::load_for(policy_path, env).unwrap().0;
    let init = box_from_json(&report.init);
    let steps: Vec<Vec<IvBox>> =
        report.steps.iter().map(|s| s.boxes.iter().map(|b| box_from_json(b)).collect()).collect();
    assert!(!steps.is_empty(), "a tube");
    let mut rng = rand::rngs::StdRng::seed_from_u64(99);
    let mut checked = 0;
    let mut e = make(env).unwrap();
    let mut runner = policy.runner();
    for _ in 0..n {
        let x0: Vec<f64> = init.iter().map(|v| v.lo + v.width() * rng.random::<f64>()).collect();
        let mut obs = e.set_state(&x0).unwrap();
        let mut state = x0;
        // a truncated episode's last state is reachable (and checked); a terminated one's need not be
        let mut truncated = false;
        for (t, boxes) in steps.iter().enumerate() {
            let inside = boxes.iter().any(|b| b.iter().zip(&state).all(|(i, v)| i.lo <= *v && *v <= i.hi));
            assert!(inside, "{env}: simulated state {state:?} at step {t} is in no box of the tube");
            checked += 1;
            if truncated || t + 1 == steps.len() {
                break;
            }
            let o = match runner.act(&obs) {
                magnets::policy::ActionOut::Discrete(a) => e.step_into(Action::Discrete(a as i64), &mut obs),
                magnets::policy::ActionOut::Continuous(v) => e.step_into(Action::Continuous(v), &mut obs),
            }
            .unwrap();
            state = e.state();
            if o.terminated {
                break;
            }
            truncated = o.truncated;
        }
    }
    checked
}

#[test]
fn cartpole_tube_holds_10000_simulated_trajectories() {
    let dir = tmp("cartpole");
    let p = cartpole_controller(&dir);
    let mut cfg = defaults("cartpole");
    cfg.steps = 15;
    cfg.simulations = 200;
    cfg.resolution = vec![0.1, 0.1, 0.02, 0.1];
    let report = reach("CartPole-v1", &p, &cfg, &dir);
    assert_eq!(report.answer, "proved", "{}", report.summary());
    assert_eq!(report.proved_steps, 15);
    assert_eq!(report.steps.len(), 16);
    let checked = assert_tube_holds_simulations("CartPole-v1", &p, &report, 10_000);
    assert_eq!(checked, 10_000 * 16, "no trajectory ended early: the pole stays up");
}

#[test]
fn mountaincar_flag_reached_and_tube_holds_simulations() {
    let dir = tmp("mountaincar");
    // push the way the car moves (energy pumping): logits (100 relu(-v), 0, 100 relu(v))
    let p = policy(
        "MountainCar-v0",
        vec![
            layer(vec![vec![0.0, -1.0], vec![0.0, 1.0]], vec![0.0, 0.0], true),
            layer(vec![vec![100.0, 0.0], vec![0.0, 0.0], vec![0.0, 100.0]], vec![0.0, 1e-4, 0.0], false),
        ],
        &dir,
    );
    let mut cfg = defaults("mountaincar");
    cfg.simulations = 500;
    cfg.init = "-0.6:-0.55,0:0".into();
    let report = reach("MountainCar-v0", &p, &cfg, &dir);
    assert_eq!(report.answer, "proved", "{}", report.summary());
    let by = report.goal_reached_by.expect("every branch at the flag");
    assert!(by <= 200);
    assert_tube_holds_simulations("MountainCar-v0", &p, &report, 10_000);
    // the flag: every simulated episode terminates by that step
    let policy = PolicyFile::load_for(&p, "MountainCar-v0").unwrap().0;
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    for _ in 0..2000 {
        let x0 = vec![-0.6 + 0.05 * rng.random::<f64>(), 0.0];
        let t = magnets::reach::simulate::simulate(&policy, "MountainCar-v0", &x0, 200).unwrap();
        assert!(t.terminated && t.states.len() - 1 <= by, "from {x0:?}: {} steps", t.states.len() - 1);
    }
}

#[test]
fn continuous_tubes_hold_simulations() {
    // Pendulum: u = -20 sin(theta) - 4 theta_dot (clipped to +-2 by the runner)
    let dir = tmp("pendulum");
    let p = policy("Pendulum-v1", vec![layer(vec![vec![0.0, -20.0, -4.0]], vec![0.0], false)], &dir);
    let mut cfg = defaults("pendulum");
    cfg.steps = 100;
    cfg.simulations = 200;
    let report = reach("Pendulum-v1", &p, &cfg, &dir);
    assert_eq!(report.answer, "proved", "{}", report.summary());
    assert_tube_holds_simulations("Pendulum-v1", &p, &report, 10_000);

    // MountainCarContinuous: full throttle the way the car moves, u = 1000 v (clipped)
    let dir = tmp("mcc");
    let p = policy("MountainCarContinuous-v0", vec![layer(vec![vec![0.0, 1000.0]], vec![0.1], false)], &dir);
    let mut cfg = defaults("mountaincar-continuous");
    cfg.simulations = 200;
    // not proved within the budget (the tube widens at the second swing): its steps still hold
    cfg.budget_s = 5.0;
    let report = reach("MountainCarContinuous-v0", &p, &cfg, &dir);
    assert_tube_holds_simulations("MountainCarContinuous-v0", &p, &report, 10_000);
}

/// x' = A x + B u with u = K x: a discretized double integrator under a stabilizing state
/// feedback, as box dynamics (the step is exact interval arithmetic of the affine map).
struct Linear;
const A: [[f64; 2]; 2] = [[1.0, 0.1], [0.0, 1.0]];
const B: [f64; 2] = [0.005, 0.1];
const K: [f32; 2] = [-1.0, -1.5];

impl BoxDynamics for Linear {
    fn state_names(&self) -> &'static [&'static str] {
        &["p", "v"]
    }
    fn observe(&self, s: &[Iv]) -> IvBox {
        s.iter().map(|v| v.to_f32()).collect()
    }
    fn step(&self, s: &[Iv], action: &ActionSet) -> IvBox {
        let ActionSet::Continuous(u) = action else { unreachable!() };
        (0..2).map(|r| s[0].scale(A[r][0]).add(s[1].scale(A[r][1])).add(u[0].scale(B[r]))).collect()
    }
    fn termination(&self, _: &[Iv]) -> Termination {
        Termination::Never
    }
    fn continuing(&self, s: &[Iv]) -> Option<IvBox> {
        Some(s.to_vec())
    }
}

#[test]
fn linear_system_tube_contains_the_exact_reachable_set_within_a_factor() {
    let net = ReluNet::new(vec![layer(vec![K.to_vec()], vec![0.0], false)]).unwrap();
    let space = Space::Box(magnets::envs::BoxSpace::new(vec![-1e3], vec![1e3]));
    let sets = PolicySets::new(net, space, magnets::verify::ExactOptions::default());
    let init = vec![Iv::new(0.9, 1.1), Iv::new(-0.1, 0.1)];
    let steps = 40;
    let settings = ReachSettings {
        steps,
        resolution: vec![0.002, 0.002],
        refine_depth: 2,
        max_boxes: 100_000,
        split: 4,
        max_init_boxes: 16,
        budget_s: 60.0,
        report_boxes: 100_000,
        exact: magnets::verify::ExactOptions::default(),
        deadline: None,
    };
    let prop = Property { safe: Some(vec![Iv::new(-1e9, 1e9), Iv::new(-1e9, 1e9)]), safe_from: 0, goal: None };
    let refined = refine(&Linear, &sets, &init, &prop, &settings, &|_, _| {});
    assert!(refined.proved());
    let tube = refined.steps(steps, usize::MAX);
    // exact: the reachable set at t is M^t applied to the box (M = A + B K, computed in f64;
    // the policy's f32 weights are exact in f64), its interval hull centre M^t c, radius |M^t| r
    let m =
        [[A[0][0] + B[0] * K[0] as f64, A[0][1] + B[0] * K[1] as f64], [B[1] * K[0] as f64, 1.0 + B[1] * K[1] as f64]];
    let mut mt: [[f64; 2]; 2] = [[1.0, 0.0], [0.0, 1.0]];
    let (c, r): ([f64; 2], [f64; 2]) = ([1.0, 0.0], [0.1, 0.1]);
    let mut worst_ratio = 0.0f64;
    for (t, boxes) in tube.iter().enumerate() {
        for d in 0..2 {
            let centre = mt[d][0] * c[0] + mt[d][1] * c[1];
            let radius = mt[d][0].abs() * r[0] + mt[d][1].abs() * r[1];
            let lo = boxes.iter().map(|b| b[d].lo).fold(f64::INFINITY, f64::min);
            let hi = boxes.iter().map(|b| b[d].hi).fold(f64::NEG_INFINITY, f64::max);
            let tol = 1e-12 * (1.0 + centre.abs() + radius);
            assert!(
                lo <= centre - radius + tol && hi >= centre + radius - tol,
                "step {t} dim {d}: tube [{lo}, {hi}] misses the exact [{}, {}]",
                centre - radius,
                centre + radius
            );
            worst_ratio = worst_ratio.max((hi - lo) / (2.0 * radius));
        }
        // the corners of the box map to the extremes of the exact set: each lies in some box
        for (sp, sv) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
            let x0 = [c[0] + sp * r[0], c[1] + sv * r[1]];
            let x = [mt[0][0] * x0[0] + mt[0][1] * x0[1], mt[1][0] * x0[0] + mt[1][1] * x0[1]];
            assert!(
                boxes.iter().any(|b| b[0].lo <= x[0] + 1e-12
                    && x[0] - 1e-12 <= b[0].hi
                    && b[1].lo <= x[1] + 1e-12
                    && x[1] - 1e-12 <= b[1].hi),
                "step {t}: corner image {x:?} outside the tube"
            );
        }
        mt = [
            [m[0][0] * mt[0][0] + m[0][1] * mt[1][0], m[0][0] * mt[0][1] + m[0][1] * mt[1][1]],
            [m[1][0] * mt[0][0] + m[1][1] * mt[1][0], m[1][0] * mt[0][1] + m[1][1] * mt[1][1]],
        ];
    }
    // the stated factor at this resolution: the tube's hull at most 2.5 times as wide as the exact
    // hull (measured 2.36; 2.99 without bisection, 1.73 at resolution 0.001: it converges)
    assert!(worst_ratio <= 2.5, "tube hull up to {worst_ratio:.3} times the exact hull's width");
}

fn magnets(args: &[&str], stdin: &str) -> std::process::Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_magnets"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(stdin.as_bytes()).unwrap();
    child.wait_with_output().unwrap()
}

#[test]
fn a_bad_policy_is_falsified_by_a_trajectory_that_fails_in_env_serve() {
    let dir = tmp("bad");
    // always push right
    let p = policy("CartPole-v1", vec![layer(vec![vec![0.0; 4], vec![0.0; 4]], vec![0.0, 1.0], false)], &dir);
    let out = magnets(&["reach", "cartpole", "--policy", p.to_str().unwrap(), "--out", dir.to_str().unwrap()], "");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("falsified"));
    let report = ReachReport::load(&dir.join("reach.json")).unwrap();
    assert_eq!(report.answer, "falsified");
    let cex = report.counterexample.expect("a counterexample");
    // replay: set the state, then the policy's actions, through env serve
    let mut input = format!("{{\"reset\":{{\"state\":{:?}}}}}\n", cex.initial_state);
    for a in &cex.actions {
        input.push_str(&format!("{{\"step\":{}}}\n", a[0] as i64));
    }
    let out = magnets(&["env", "serve", "cartpole"], &input);
    let lines: Vec<serde_json::Value> =
        String::from_utf8_lossy(&out.stdout).lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), cex.actions.len() + 1);
    let last = lines.last().unwrap();
    assert_eq!(last["terminated"], true, "the replay ends the episode: the pole fell or the cart left");
    assert_eq!(cex.step, cex.actions.len());
    let s: Vec<f64> = last["state"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert!(s[0].abs() > 2.4 || s[2].abs() > 12.0 * 2.0 * std::f64::consts::PI / 360.0, "unsafe: {s:?}");
    assert_eq!(s, *cex.states.last().unwrap(), "the reported states are the env's");
}

#[test]
fn an_invariant_maps_sampled_states_into_itself() {
    let dir = tmp("invariant");
    // a pendulum held up by a strong PD controller has a small invariant
    let p = policy("Pendulum-v1", vec![layer(vec![vec![0.0, -20.0, -4.0]], vec![0.0], false)], &dir);
    let mut cfg = defaults("pendulum");
    cfg.invariant = true;
    cfg.simulations = 300;
    let report = reach("Pendulum-v1", &p, &cfg, &dir);
    let inv = report.invariant.as_ref().expect("an invariant search");
    assert!(inv.holds, "{}", report.summary());
    assert_eq!(report.answer, "proved");
    let cells: Vec<IvBox> = inv.boxes.iter().map(|b| box_from_json(b)).collect();
    let inside = |x: &[f64]| cells.iter().any(|b| b.iter().zip(x).all(|(i, v)| i.lo <= *v && *v <= i.hi));
    let policy = PolicyFile::load_for(&p, "Pendulum-v1").unwrap().0;
    let mut rng = rand::rngs::StdRng::seed_from_u64(8);
    // states inside B step to states inside B (one step of the env itself)
    for _ in 0..20_000 {
        let c = &cells[rng.random_range(0..cells.len())];
        let x: Vec<f64> = c.iter().map(|v| v.lo + v.width() * rng.random::<f64>()).collect();
        let t = magnets::reach::simulate::simulate(&policy, "Pendulum-v1", &x, 1).unwrap();
        assert!(inside(&t.states[1]), "{x:?} steps to {:?}, outside the invariant", t.states[1]);
        assert!(t.states[1][0].abs() <= 0.5, "inside the safe set");
    }
}

#[test]
fn bad_input_gets_one_clear_line() {
    let dir = tmp("badinput");
    let p = cartpole_controller(&dir);
    let ps = p.to_str().unwrap();
    let cases: [(&[&str], &str); 6] = [
        (&["reach", "cartpole", "--policy", ps, "--init", "0:1,0:1"], "has 2 dimensions, the state has 4"),
        (&["reach", "cartpole", "--policy", ps, "--init", "0:1,0:1,0.2:0.1,0:1"], "lo 0.2 is above hi 0.1"),
        (&["reach", "lunarlander", "--policy", ps], "no dynamics over boxes"),
        (&["reach", "cartpole", "--policy", ps, "--steps", "501"], "time limit"),
        (&["reach", "cartpole", "--policy", ps, "--steps", "20", "--safe-from", "21"], "beyond the horizon"),
        (&["reach", "cartpole", "--policy", ps, "--safe-from", "3", "--invariant"], "--safe-from 3 needs the tube"),
    ];
    for (args, want) in cases {
        let out = magnets(args, "");
        assert!(!out.status.success(), "{args:?} should fail");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
        assert!(err.contains(want), "{args:?}: '{err}' should say '{want}'");
    }
}

/// ARCH-COMP's single pendulum: the reference trajectories of
/// `tests/fixtures/make_arch_single_pendulum.py` (scipy's DOP853 at 1e-12, the ONNX controller
/// in float64 numpy).
mod arch_single_pendulum {
    use super::*;

    const ENV: &str = "ArchSinglePendulum-v0";
    const CONTROLLER: &str = "assets/arch-comp/single_pendulum_controller.onnx";

    fn fixture() -> serde_json::Value {
        let text = std::fs::read_to_string("tests/fixtures/arch_single_pendulum.json").unwrap();
        serde_json::from_str(&text).unwrap()
    }

    fn vec_of(v: &serde_json::Value) -> Vec<f64> {
        v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
    }

    fn max_gap(a: &[f64], b: &[f64]) -> f64 {
        a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
    }

    #[test]
    fn the_env_integrates_as_the_reference() {
        let mut e = make(ENV).unwrap();
        for case in fixture()["open_loop"].as_array().unwrap() {
            e.set_state(&vec_of(&case["initial_state"])).unwrap();
            let states = case["states"].as_array().unwrap();
            for (t, u) in vec_of(&case["torques"]).iter().enumerate() {
                e.step(Action::Continuous(&[*u as f32])).unwrap();
                let gap = max_gap(&e.state(), &vec_of(&states[t + 1]));
                assert!(gap < 1e-9, "step {}: {:?} vs {}: {gap}", t + 1, e.state(), states[t + 1]);
            }
        }
    }

    #[test]
    fn the_published_controller_closes_the_loop_as_the_reference() {
        let policy = PolicyFile::load_for(Path::new(CONTROLLER), ENV).unwrap().0;
        let mut runner = policy.runner();
        let mut e = make(ENV).unwrap();
        for case in fixture()["closed_loop"].as_array().unwrap() {
            let mut obs = e.set_state(&vec_of(&case["initial_state"])).unwrap();
            let (states, torques) = (case["states"].as_array().unwrap(), vec_of(&case["torques"]));
            for (t, want) in torques.iter().enumerate() {
                let magnets::policy::ActionOut::Continuous(u) = runner.act(&obs) else { panic!("a torque") };
                // the controller reads f32 observations here, float64 states there
                assert!((u[0] as f64 - want).abs() < 1e-5, "step {t}: torque {} vs {want}", u[0]);
                e.step_into(Action::Continuous(u), &mut obs).unwrap();
                let gap = max_gap(&e.state(), &vec_of(&states[t + 1]));
                assert!(gap < 1e-6, "step {}: {:?} vs {}", t + 1, e.state(), states[t + 1]);
            }
        }
    }

    /// The benchmark's published answer, falsified, with a counterexample that the reference
    /// integration confirms: from the initial set's top corner theta is above 1 at t = 0.5 s.
    #[test]
    fn reach_falsifies_the_benchmark_with_a_real_counterexample() {
        let dir = tmp("arch-sp");
        let report = reach(ENV, Path::new(CONTROLLER), &defaults("arch-single-pendulum"), &dir);
        assert_eq!(report.answer, "falsified", "{}", report.summary());
        let cex = report.counterexample.expect("a counterexample");
        let theta = cex.states[cex.step][0];
        assert!((10..=20).contains(&cex.step) && !(0.0..=1.0).contains(&theta), "{cex:?}");
        let reference = fixture()["closed_loop"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| vec_of(&c["initial_state"]) == cex.initial_state)
            .cloned()
            .expect("the counterexample starts at a corner of the initial set, as a fixture trajectory does");
        let ref_theta = reference["states"][cex.step][0].as_f64().unwrap();
        assert!(ref_theta > 1.0 && (ref_theta - theta).abs() < 1e-6, "reference {ref_theta}, ours {theta}");
    }

    /// On a part of the initial set the property holds: proved, and the tube holds 10,000
    /// simulated trajectories.
    #[test]
    fn a_proof_on_part_of_the_initial_set_holds_simulations() {
        let dir = tmp("arch-sp-part");
        let mut cfg = defaults("arch-single-pendulum");
        cfg.init = "1:1.05,0:0.05".into();
        cfg.simulations = 500;
        let p = Path::new(CONTROLLER);
        let report = reach(ENV, p, &cfg, &dir);
        assert_eq!(report.answer, "proved", "{}", report.summary());
        assert_eq!(report.proved_steps, 20);
        assert_eq!(assert_tube_holds_simulations(ENV, p, &report, 10_000), 10_000 * 21);
    }
}

/// Acrobot's RK4 over boxes: the tube of a velocity-pumping policy (torque along the first
/// link's swing) holds 10,000 simulated trajectories for as long as it goes.
#[test]
fn acrobot_tube_holds_simulations() {
    let dir = tmp("acrobot");
    // logits (-dtheta1, 0, dtheta1) over (cos1, sin1, cos2, sin2, dtheta1, dtheta2)
    let row = |c: f32| vec![0.0, 0.0, 0.0, 0.0, c, 0.0];
    let p = policy("Acrobot-v1", vec![layer(vec![row(-1.0), row(0.0), row(1.0)], vec![0.0, 1e-3, 0.0], false)], &dir);
    let mut cfg = defaults("acrobot");
    cfg.steps = 3;
    cfg.simulations = 200;
    cfg.budget_s = 20.0;
    let report = reach("Acrobot-v1", &p, &cfg, &dir);
    assert!(report.steps.len() >= 3, "{}", report.summary());
    assert_tube_holds_simulations("Acrobot-v1", &p, &report, 10_000);
}
