//! The Gymnasium bridge (`--features gym`, alias `mujoco`; needs `pip install "gymnasium[mujoco]"`):
//! a bridged `gym:CartPole-v1` against our native CartPole from the same states and actions,
//! the worker protocol against the in-process env, MuJoCo specs and states, and the errors.
#![cfg(feature = "gym")]

use magnets::envs::gym::GymRequest;
use magnets::envs::{self, Action, ActionBatch, Env, EnvError, VecEnv};

/// A balancing controller with a twist, so that episodes run long and both actions occur.
fn cartpole_action(obs: &[f32], t: usize) -> i64 {
    let push_right = obs[2] + 0.3 * obs[3] > 0.0;
    (push_right ^ (t % 7 == 3)) as i64
}

/// Step both envs from their current (equal) state until the episode ends or `max` steps,
/// comparing everything they return.
fn run_side_by_side(native: &mut dyn Env, bridged: &mut dyn Env, mut obs: Vec<f32>, max: usize) -> usize {
    let (mut o_n, mut o_b) = (obs.clone(), obs.clone());
    for t in 0..max {
        let a = cartpole_action(&obs, t);
        let s_n = native.step_into(Action::Discrete(a), &mut o_n).unwrap();
        let s_b = bridged.step_into(Action::Discrete(a), &mut o_b).unwrap();
        assert_eq!(o_n, o_b, "observation after step {t}");
        assert_eq!(s_n, s_b, "reward and flags after step {t}");
        assert_eq!(native.state(), bridged.state(), "state after step {t}");
        obs.clone_from(&o_n);
        if s_n.terminated || s_n.truncated {
            return t + 1;
        }
    }
    max
}

#[test]
fn bridged_cartpole_follows_native_cartpole_from_the_same_states_and_actions() {
    let mut native = envs::make("cartpole").unwrap();
    let mut bridged = envs::make("gym:CartPole-v1").unwrap();
    assert_eq!(bridged.spec().id, "gym:CartPole-v1");
    assert_eq!(bridged.spec().observation_space, native.spec().observation_space);
    assert_eq!(bridged.spec().action_space, native.spec().action_space);
    assert_eq!(bridged.spec().max_episode_steps, Some(500));
    assert_eq!(bridged.spec().observation_names, native.spec().observation_names);
    bridged.reset(Some(0));
    native.reset(Some(0));
    let starts: [[f64; 4]; 4] =
        [[0.01, -0.02, 0.03, 0.04], [0.0, 0.0, 0.0, 0.0], [-1.2, 0.5, -0.15, 0.9], [2.0, 1.5, 0.1, -1.0]];
    let mut lengths = Vec::new();
    for s in starts {
        let o_n = native.set_state(&s).unwrap();
        let o_b = bridged.set_state(&s).unwrap();
        assert_eq!(o_n, o_b, "observation of state {s:?}");
        lengths.push(run_side_by_side(native.as_mut(), bridged.as_mut(), o_n, 600));
    }
    // some episodes fall, and one balances until the 500-step time limit truncates it in both
    assert!(lengths.contains(&500), "{lengths:?}");
    assert!(lengths.iter().any(|&l| l < 500), "{lengths:?}");
    // after the end, both refuse another step alike
    let e_n = native.step(Action::Discrete(0)).unwrap_err();
    let e_b = bridged.step(Action::Discrete(0)).unwrap_err();
    assert!(matches!(e_n, EnvError::EpisodeOver { .. }) && matches!(e_b, EnvError::EpisodeOver { .. }));
    assert!(matches!(bridged.set_state(&[0.0; 3]), Err(EnvError::StateDim { expected: 4, .. })));
}

#[test]
fn workers_step_exactly_like_envs_in_this_process() {
    // 5 envs over the worker processes (shared, split-phase, autoreset in the worker) against
    // 5 in-process envs stepped one by one with the same seeds and actions
    let n = 5;
    let request = GymRequest::from_prefixed("gym:CartPole-v1").unwrap();
    let mut venv = VecEnv::from_envs(envs::gym::make_workers(&request, n).unwrap());
    let mut local: Vec<Box<dyn Env>> = (0..n).map(|_| envs::make("gym:CartPole-v1").unwrap()).collect();
    venv.reset(7);
    let od = 4;
    let mut obs: Vec<Vec<f32>> =
        local.iter_mut().enumerate().map(|(i, e)| e.reset(Some(magnets::seeds::mix(7, i as u64)))).collect();
    for i in 0..n {
        assert_eq!(&venv.obs()[i * od..(i + 1) * od], obs[i].as_slice(), "reset of env {i}");
    }
    let mut ended = 0;
    for t in 0..300 {
        let actions: Vec<i64> = (0..n).map(|i| ((t * 3 + i * 5) % 4 == 0) as i64).collect();
        venv.step(ActionBatch::Discrete(&actions)).unwrap();
        for i in 0..n {
            let s = local[i].step(Action::Discrete(actions[i])).unwrap();
            assert_eq!(venv.rewards()[i], s.reward);
            assert_eq!((venv.terminated()[i], venv.truncated()[i]), (s.terminated, s.truncated), "env {i} step {t}");
            if s.terminated || s.truncated {
                ended += 1;
                assert_eq!(&venv.final_obs()[i * od..(i + 1) * od], s.obs.as_slice());
                obs[i] = local[i].reset(None);
            } else {
                obs[i] = s.obs;
            }
            assert_eq!(&venv.obs()[i * od..(i + 1) * od], obs[i].as_slice(), "env {i} step {t}");
        }
    }
    assert!(ended > 10, "episodes ended: {ended}");
    // a bad batch is refused before any worker steps
    assert!(matches!(venv.step(ActionBatch::Discrete(&[0, 1, 2, 0, 0])), Err(EnvError::ActionOutOfRange { .. })));
}

#[test]
fn inverted_pendulum_has_gymnasiums_spec_and_a_settable_mujoco_state() {
    let mut env = envs::make("inverted-pendulum").unwrap();
    let spec = env.spec().clone();
    assert_eq!(spec.id, "InvertedPendulum-v5");
    assert_eq!(spec.obs_dim(), 4);
    assert_eq!(spec.action_space, envs::Space::Box(envs::BoxSpace::new(vec![-3.0], vec![3.0])));
    assert_eq!((spec.max_episode_steps, spec.reward_threshold), (Some(1000), Some(950.0)));
    assert!(!env.has_scene());
    env.reset(Some(0));
    // the state is qpos (cart, hinge) then qvel; the observation is the same four numbers
    let state = [0.3, -0.05, 0.2, 0.1];
    let obs = env.set_state(&state).unwrap();
    assert_eq!(obs, state.iter().map(|&x| x as f32).collect::<Vec<_>>());
    assert_eq!(env.state(), state.to_vec());
    // pushing right accelerates the cart right; a pole past 0.2 rad terminates (reward 1 per step)
    let s = env.step(Action::Continuous(&[3.0])).unwrap();
    assert!(s.obs[2] > 0.2, "{:?}", s.obs);
    assert_eq!(s.reward, 1.0);
    env.set_state(&[0.0, 0.25, 0.0, 0.0]).unwrap();
    assert!(env.step(Action::Continuous(&[0.0])).unwrap().terminated);
    assert!(matches!(env.step(Action::Continuous(&[0.0])), Err(EnvError::EpisodeOver { .. })));
    env.reset(None);
    assert!(matches!(env.step(Action::Discrete(1)), Err(EnvError::ActionKind { .. })));
    assert!(matches!(env.set_state(&[0.0; 3]), Err(EnvError::StateDim { expected: 4, .. })));
}

#[test]
fn unknown_ids_and_bad_options_get_one_clear_line() {
    let in_process = |id: &str| envs::make(id).map(|_| ());
    let workers = |id: &str| envs::gym::make_workers(&GymRequest::from_prefixed(id).unwrap(), 2).map(|_| ());
    let makers: [&dyn Fn(&str) -> Result<(), EnvError>; 2] = [&in_process, &workers];
    for make in makers {
        let msg = make("gym:NoSuchEnv-v0").unwrap_err().to_string();
        assert!(msg.contains("unknown Gymnasium id 'NoSuchEnv-v0'"), "{msg}");
        assert!(!msg.contains('\n'), "{msg}");
        let msg = make("gym:CartPole-v1:no_such_option=3").unwrap_err().to_string();
        assert!(msg.contains("no_such_option"), "{msg}");
    }
    // Gymnasium's own options reach gymnasium.make
    let e = envs::make("gym:CartPole-v1:max_episode_steps=20").unwrap();
    assert_eq!(e.spec().max_episode_steps, Some(20));
}

#[test]
fn a_python_without_gymnasium_is_told_what_to_install() {
    // a `gymnasium` package that fails to import, ahead of the real one on PYTHONPATH
    let dir = std::env::temp_dir().join(format!("magnets-no-gym-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("gymnasium")).unwrap();
    std::fs::write(
        dir.join("gymnasium/__init__.py"),
        "raise ModuleNotFoundError(\"No module named 'gymnasium'\", name='gymnasium')\n",
    )
    .unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_magnets"))
        .args(["train", "inverted-pendulum", "--steps", "1000", "--out"])
        .arg(dir.join("run"))
        .env("PYTHONPATH", &dir)
        .stdin(std::process::Stdio::null())
        .output()
        .unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("pip install \"gymnasium[mujoco]\""), "{err}");
    assert!(err.contains("has no gymnasium"), "{err}");
}

#[test]
fn prefixed_ids_split_into_id_and_kwargs() {
    let r = GymRequest::from_prefixed("gym:Hopper-v5:terminate_when_unhealthy=False, frame_skip=4").unwrap();
    assert_eq!(r.gym_id, "Hopper-v5");
    assert_eq!(
        r.kwargs,
        vec![
            ("terminate_when_unhealthy".to_string(), "False".to_string()),
            ("frame_skip".to_string(), "4".to_string())
        ]
    );
    assert_eq!(r.spec_id, "gym:Hopper-v5:terminate_when_unhealthy=False, frame_skip=4");
    // Gymnasium's module:Id form keeps its colon
    let m = GymRequest::from_prefixed("gym:my_pkg:MyEnv-v0").unwrap();
    assert_eq!((m.gym_id.as_str(), m.kwargs.len()), ("my_pkg:MyEnv-v0", 0));
    assert!(GymRequest::from_prefixed("gym:").is_err());
    assert!(GymRequest::from_prefixed("gym:Hopper-v5:a=1,b").is_err());
    assert!(envs::is_gym_id("GYM:CartPole-v1") && !envs::is_gym_id("gy"));
    let e = GymRequest::from_entry("Ant-v5", &[("ctrl_cost_weight".to_string(), "0.1".to_string())]);
    assert_eq!(e.spec_id, "Ant-v5:ctrl_cost_weight=0.1");
}

#[test]
fn what_a_python_env_prints_does_not_reach_the_worker_pipe() {
    // an env (Gymnasium's `module:Id` form) that prints on every reset and step
    let dir = std::env::temp_dir().join(format!("magnets-noisy-env-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("noisy_env.py"),
        r#"import gymnasium as gym
import numpy as np

class Noisy(gym.Env):
    observation_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
    action_space = gym.spaces.Discrete(2)

    def reset(self, seed=None, options=None):
        super().reset(seed=seed)
        print("noisy reset", flush=True)
        self.t = 0
        return np.zeros(2, np.float32), {}

    def step(self, action):
        print("noisy step", action, flush=True)
        self.t += 1
        return np.full(2, 0.5, np.float32), 1.0, self.t >= 5, False, {}

gym.register("Noisy-v0", entry_point=Noisy, max_episode_steps=100)
"#,
    )
    .unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_magnets"))
        .args(["bench", "envs", "--env", "gym:noisy_env:Noisy-v0", "--num-envs", "3", "--seconds", "0.3", "--json"])
        .env("PYTHONPATH", &dir)
        .env(envs::gym::WORKERS_VAR, "1")
        .stdin(std::process::Stdio::null())
        .output()
        .unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "{stderr}");
    // the workers' prints went to stderr; the VecEnv's line is there and well formed
    assert!(stderr.contains("noisy step"), "{stderr}");
    let vec_line = stdout.lines().find(|l| l.contains("\"num_envs\":3")).expect(&stdout);
    let v: serde_json::Value = serde_json::from_str(vec_line).unwrap();
    assert!(v["steps_per_s"].as_f64().unwrap() > 0.0);
}

/// An env (Gymnasium's `module:Id` form) whose reset number `FAIL_AT_RESET` raises: the command
/// line says so in one error line, whether the env runs in this process (`eval`, the third of
/// its five resets) or in a worker (`bench envs`, its first reset, before any timing).
#[test]
fn a_python_reset_that_raises_is_one_error_line() {
    let dir = std::env::temp_dir().join(format!("magnets-failing-env-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("failing_env.py"),
        r#"import os
import gymnasium as gym
import numpy as np

class Failing(gym.Env):
    observation_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
    action_space = gym.spaces.Discrete(2)
    resets = 0

    def reset(self, seed=None, options=None):
        super().reset(seed=seed)
        Failing.resets += 1
        if Failing.resets >= int(os.environ["FAIL_AT_RESET"]):
            raise RuntimeError("the robot is unplugged")
        self.t = 0
        return np.zeros(2, np.float32), {}

    def step(self, action):
        self.t += 1
        return np.zeros(2, np.float32), 1.0, self.t >= 3, False, {}

gym.register("Failing-v0", entry_point=Failing, max_episode_steps=100)
"#,
    )
    .unwrap();
    let id = "gym:failing_env:Failing-v0";
    let runs: [(&str, &[&str]); 2] = [
        ("3", &["eval", id, "--policy", "random", "--episodes", "5"]),
        ("1", &["bench", "envs", "--env", id, "--num-envs", "1", "--seconds", "0.3"]),
    ];
    for (fail_at, args) in runs {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_magnets"))
            .args(args)
            .env("PYTHONPATH", &dir)
            .env("FAIL_AT_RESET", fail_at)
            .env(envs::gym::WORKERS_VAR, "1")
            .stdin(std::process::Stdio::null())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        let line = format!("error: {id}: reset: RuntimeError: the robot is unplugged");
        assert!(stderr.lines().any(|l| l == line), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `{"reset": {"state": [...]}}` starts an episode on a bridged env that was never reset, as it
/// does on a native one: in process, in a worker, and through `env serve`.
#[test]
fn a_state_starts_an_episode_on_a_fresh_bridged_env() {
    let s = [0.0, 0.0, 0.1, 0.0];
    let mut native = envs::make("cartpole").unwrap();
    let want = native.set_state(&s).unwrap();
    let mut fresh = envs::make("gym:CartPole-v1").unwrap();
    assert_eq!(fresh.set_state(&s).unwrap(), want);
    assert_eq!(fresh.step(Action::Discrete(1)).unwrap().obs, native.step(Action::Discrete(1)).unwrap().obs);
    let mut in_worker = envs::gym::make_workers(&GymRequest::from_prefixed("gym:CartPole-v1").unwrap(), 1).unwrap();
    assert_eq!(in_worker[0].set_state(&s).unwrap(), want);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_magnets"))
        .args(["env", "serve", "gym:CartPole-v1"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .and_then(|mut child| {
            use std::io::Write;
            child.stdin.take().unwrap().write_all(b"{\"reset\":{\"state\":[0,0,0.1,0]}}\n{\"step\":1}\n")?;
            child.wait_with_output()
        })
        .unwrap();
    let lines: Vec<serde_json::Value> =
        String::from_utf8_lossy(&out.stdout).lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 2, "{lines:?}");
    assert_eq!(lines[0]["state"], serde_json::json!([0.0, 0.0, 0.1, 0.0]), "{}", lines[0]);
    assert!(lines[1]["reward"].as_f64().is_some(), "{}", lines[1]);
}
