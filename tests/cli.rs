//! The command line as a user drives it: env serve's protocol, envs, bench envs, pipeline.

use serde_json::Value;
use std::io::Write;
use std::process::{Command, Output, Stdio};

fn magnets(args: &[&str], stdin: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_magnets"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run magnets");
    child.stdin.take().unwrap().write_all(stdin.as_bytes()).unwrap();
    child.wait_with_output().unwrap()
}

fn json_lines(out: &Output) -> Vec<Value> {
    String::from_utf8_lossy(&out.stdout).lines().map(|l| serde_json::from_str(l).expect(l)).collect()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

#[test]
fn serve_answers_reset_and_step_and_survives_bad_lines() {
    let out = magnets(&["env", "serve", "cartpole"], "{\"reset\":{\"seed\":0}}\n{\"step\":1}\n");
    assert!(out.status.success());
    let lines = json_lines(&out);
    assert_eq!(lines.len(), 2);
    assert_eq!(floats(&lines[0]["obs"]).len(), 4);
    assert_eq!(floats(&lines[0]["state"]).len(), 4);
    assert_eq!(lines[1]["reward"], 1.0);
    assert_eq!(lines[1]["terminated"], false);
    assert_eq!(lines[1]["truncated"], false);

    let input = "{\"step\":0}\nnot json\n{\"reset\":{\"state\":[0,0,0.1,0]}}\n{\"jump\":1}\n{\"step\":3}\n\
                 {\"reset\":{\"state\":[1]}}\n{\"step\":0}\n{\"spec\":null}\n";
    let out = magnets(&["env", "serve", "CartPole-v1"], input);
    assert!(out.status.success(), "end of input ends with status 0");
    let l = json_lines(&out);
    assert_eq!(l.len(), 8, "one reply per request line");
    assert!(l[0]["error"].as_str().unwrap().contains("before reset"));
    assert!(l[1]["error"].as_str().unwrap().contains("malformed JSON"));
    assert_eq!(floats(&l[2]["state"]), vec![0.0, 0.0, 0.1, 0.0]);
    assert!(l[3]["error"].as_str().unwrap().contains("unknown command 'jump'"));
    assert!(l[4]["error"].as_str().unwrap().contains("outside Discrete(2)"));
    assert!(l[5]["error"].as_str().unwrap().contains("state has 1 values"));
    // the episode set before the bad lines goes on: hand-derived first Euler step from theta = 0.1
    let s = floats(&l[6]["state"]);
    assert_eq!(s[0], 0.0);
    assert_eq!(s[2], 0.1);
    assert!(s[1] < 0.0 && s[3] > 0.0, "pushing left from theta = 0.1: cart moves left, pole falls right");
    assert_eq!(l[7]["id"], "CartPole-v1");
    assert_eq!(l[7]["action_space"]["n"], 2);
    assert_eq!(l[7]["max_episode_steps"], 500);
    assert_eq!(l[7]["reward_threshold"], 475.0);
}

#[test]
fn serve_takes_continuous_actions_as_arrays() {
    let input = "{\"reset\":{\"seed\":1}}\n{\"step\":[0.3]}\n{\"step\":[5.0]}\n{\"step\":0.3}\n{\"step\":[0.1,0.2]}\n";
    let l = json_lines(&magnets(&["env", "serve", "pendulum"], input));
    assert_eq!(l.len(), 5);
    assert!(l[1]["reward"].as_f64().unwrap() < 0.0);
    assert!(l[2]["error"].as_str().unwrap().contains("outside the action space"));
    assert!(l[3]["error"].as_str().unwrap().contains("array of 1 numbers"));
    assert!(l[4]["error"].as_str().unwrap().contains("2 values"));
}

#[test]
fn serve_runs_lunarlander_and_restores_its_state() {
    let out = magnets(
        &["env", "serve", "lunarlander"],
        "{\"reset\":{\"seed\":3}}\n{\"step\":2}\n{\"step\":0}\n{\"spec\":null}\n{\"reset\":{\"seed\":3}}\n{\"step\":0}\n",
    );
    assert!(out.status.success());
    let l = json_lines(&out);
    assert_eq!(l.len(), 6);
    assert_eq!(floats(&l[0]["obs"]).len(), 8);
    assert_eq!(floats(&l[0]["state"]).len(), 31, "hull, 2 legs, 11 terrain heights, 2 wind indices");
    // the main engine's impulse, 13 * (4 + 2d)/30 N s with the dispersion draw d in [-1, 1]
    // (at least 0.87 N s on ~4.96 kg: +0.17 m/s), against the same step without it; observed
    // vertical speed is scaled by 20/3/50
    let vy = |k: usize| floats(&l[k]["obs"])[3];
    assert_eq!(l[4]["obs"], l[0]["obs"], "the same seed, the same start");
    assert!(vy(1) > vy(5) + 0.015, "main engine: vy {} against {} without it", vy(1), vy(5));
    assert!(vy(2) < vy(1), "no engine: falling again");
    assert_eq!(l[1]["terminated"], false);
    assert_eq!(l[3]["id"], "LunarLander-v3");
    assert_eq!(l[3]["action_space"]["n"], 4);
    assert_eq!(l[3]["max_episode_steps"], 1000);
    assert_eq!(l[3]["reward_threshold"], 200.0);
    // the state of a reply restores that moment: the same observation, the same next step
    let input = format!("{{\"reset\":{{\"state\":{}}}}}\n{{\"step\":0}}\n", l[1]["state"]);
    let back = json_lines(&magnets(&["env", "serve", "lunarlander"], &input));
    for (ours, theirs) in [(&back[0]["obs"], &l[1]["obs"]), (&back[1]["obs"], &l[2]["obs"])] {
        for (a, b) in floats(ours).iter().zip(floats(theirs)) {
            assert!((a - b).abs() <= 1e-5, "{ours} vs {theirs}");
        }
    }
    let cont = json_lines(&magnets(
        &["env", "serve", "lunarlander-continuous"],
        "{\"reset\":{\"seed\":0}}\n{\"step\":[0.8,-0.7]}\n",
    ));
    assert!(cont[1]["reward"].as_f64().is_some(), "{}", cont[1]);
}

#[test]
fn unknown_env_is_one_clear_error() {
    let out = magnets(&["env", "serve", "nope"], "");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("unknown env 'nope'") && err.contains("cartpole (CartPole-v1)"), "{err}");
}

#[test]
fn envs_lists_every_env() {
    let out = magnets(&["envs"], "");
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for id in ["CartPole-v1", "MountainCar-v0", "MountainCarContinuous-v0", "Acrobot-v1", "Pendulum-v1"] {
        assert!(text.contains(id), "{text}");
    }
    // a wide box is summarized on its line: shape and the range of its bounds
    let point = text.lines().find(|l| l.starts_with("SafetyPointGoal1")).expect("PointGoal1's row");
    assert!(point.contains("Box((60,), low -inf..0, high 1..inf)") && point.len() < 160, "{point}");
    let cartpole = text.lines().find(|l| l.starts_with("CartPole-v1")).unwrap();
    assert!(cartpole.contains("Box([-4.8, -inf, -0.41887903, -inf], [4.8, inf, 0.41887903, inf], (4,))"), "{cartpole}");
    // and given in full as JSON
    let out = magnets(&["envs", "--json"], "");
    assert!(out.status.success());
    let rows: Vec<serde_json::Value> =
        String::from_utf8_lossy(&out.stdout).lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let point = rows.iter().find(|r| r["id"] == "SafetyPointGoal1-v0").unwrap();
    assert_eq!(point["observation_space"]["low"].as_array().unwrap().len(), 60);
    assert_eq!(point["action_space"]["type"], "box");
    let cartpole = rows.iter().find(|r| r["id"] == "CartPole-v1").unwrap();
    assert_eq!(
        (cartpole["max_episode_steps"].as_u64(), cartpole["reward_threshold"].as_f64()),
        (Some(500), Some(475.0))
    );
}

#[test]
fn bench_envs_prints_json_lines() {
    let out = magnets(&["bench", "envs", "--env", "acrobot", "--num-envs", "8", "--seconds", "0.05", "--json"], "");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let l = json_lines(&out);
    assert_eq!(l.len(), 2);
    assert_eq!(l[0]["env"], "Acrobot-v1");
    assert_eq!(l[0]["num_envs"], 1);
    assert_eq!(l[0]["threads"], 1);
    assert_eq!(l[1]["num_envs"], 8);
    assert!(l.iter().all(|m| m["steps_per_s"].as_f64().unwrap() > 0.0));
}

#[test]
fn pipeline_rejects_bad_input_with_one_clear_line() {
    let out = magnets(&["pipeline", "cartpol"], "");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown env 'cartpol'"));
    let out = magnets(&["pipeline", "cartpole", "--layer-m", "0"], "");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("magnets.layer_m"), "{err}");
    // a seed whose DAgger rounds (CartPole: 2 of 20 episodes) would reach the report seeds
    // (from 1,000,000) is refused before anything trains or is written
    let run_dir = std::env::temp_dir().join(format!("magnets-lateseed-{}", std::process::id()));
    let out = magnets(&["pipeline", "cartpole", "--seed", "800000", "--out", run_dir.to_str().unwrap()], "");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.lines().last().is_some_and(|l| l.contains("DAgger round 2 of seed 800000")), "{err}");
    assert!(!run_dir.exists(), "nothing is written");
    let dir = std::env::temp_dir().join(format!("magnets-badcfg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("bad.toml");
    std::fs::write(
        &cfg,
        "[ppo]
learning_rate = 3
",
    )
    .unwrap();
    let out = magnets(&["train", "cartpole", "--config", cfg.to_str().unwrap()], "");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.toml") && err.contains("learning_rate"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn render_without_an_adapter_draws_on_the_cpu_or_says_what_to_install() {
    // WGPU_BACKEND=metal leaves no backend on Linux: the same answer as a machine without EGL
    let dir = std::env::temp_dir().join(format!("magnets-noadapter-{}", std::process::id()));
    let render = |rasterizer: &str| {
        Command::new(env!("CARGO_BIN_EXE_magnets"))
            .args(["render", "cartpole", "--frames", "2", "--rasterizer", rasterizer, "--out"])
            .arg(&dir)
            .env("WGPU_BACKEND", "metal")
            .stdin(Stdio::null())
            .output()
            .unwrap()
    };
    let out = render("gpu");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("no graphics adapter") && err.contains("apt-get install libegl1"), "{err}");
    assert!(!dir.join("frame_0000.png").exists());
    // the default falls back to the CPU rasterizer and says why
    let out = render("auto");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(said.contains("CPU (tiny-skia; wgpu found no adapter"), "{said}");
    assert!(dir.join("frame_0000.png").exists() && dir.join("frame_0001.png").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn verify_shards_merge_into_the_whole_grid() {
    let dir = std::env::temp_dir().join(format!("magnets-shards-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // a CartPole policy from the IR: one linear layer is enough for the bookkeeping
    let policy = dir.join("p.json");
    std::fs::write(
        &policy,
        r#"{"env":"CartPole-v1","kind":"original","action_space":{"type":"discrete","n":2},
            "net":{"relu":{"layers":[{"w":[[1,2,3,4],[-1,0.5,-3,2]],"b":[0,0.1],"relu":false}]}}}"#,
    )
    .unwrap();
    let run = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_magnets"))
            .args(args)
            .current_dir(&dir)
            .stdin(Stdio::null())
            .output()
            .unwrap();
        (out.status.success(), String::from_utf8_lossy(&out.stderr).to_string())
    };
    let p = policy.to_str().unwrap();
    assert!(
        run(&["verify", "cartpole", "--policy", p, "--method", "random", "--samples", "50", "--out", "all.json"]).0
    );
    for k in 0..3 {
        let (ok, err) = run(&[
            "verify",
            "cartpole",
            "--policy",
            p,
            "--method",
            "random",
            "--samples",
            "50",
            "--shard",
            &format!("{k}/3"),
            "--out",
            &format!("s{k}.json"),
        ]);
        assert!(ok, "{err}");
    }
    let (ok, err) = run(&["verify", "merge", "s0.json", "s1.json", "s2.json", "--out", "merged.json"]);
    assert!(ok, "{err}");
    let read = |f: &str| -> Value { serde_json::from_str(&std::fs::read_to_string(dir.join(f)).unwrap()).unwrap() };
    let (all, merged) = (read("all.json"), read("merged.json"));
    assert_eq!(all["cubes"], merged["cubes"], "shards + merge = one run");
    assert_eq!(merged["cubes"].as_array().unwrap().len(), 1024);
    // a missing shard and a doubled one are errors that say so
    let (ok, err) = run(&["verify", "merge", "s0.json", "s2.json", "--out", "bad.json"]);
    assert!(!ok && err.contains("in no report"), "{err}");
    let (ok, err) = run(&["verify", "merge", "s0.json", "s0.json", "s1.json", "s2.json", "--out", "bad.json"]);
    assert!(!ok && err.contains("more than one report"), "{err}");
    let (ok, err) = run(&["verify", "cartpole", "--policy", p, "--shard", "3/3"]);
    assert!(!ok && err.contains("0 <= K < N"), "{err}");
    assert!(!dir.join("bad.json").exists());
}

/// `train --eval-every` evaluates the policy as `magnets eval` does (the same episodes, from
/// seeds of their own: 3,000,000), writes eval.csv, and `--stop-when-solved` ends training at the first row at the
/// threshold; without a threshold it asks for --target.
#[test]
fn train_evaluates_periodically_and_stops_when_solved() {
    let dir = std::env::temp_dir().join(format!("magnets-evalevery-{}", std::process::id()));
    let d = dir.to_str().unwrap();
    let out = magnets(&["train", "cartpole", "--eval-every", "2048", "--stop-when-solved", "--out", d], "");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(dir.join("eval.csv")).unwrap();
    let rows: Vec<Vec<f64>> =
        text.lines().skip(1).map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    assert!(text.starts_with("steps,wall_s,mean,std,mean_length\n") && !rows.is_empty());
    let last = rows.last().unwrap();
    assert!(last[2] >= 475.0 && rows[..rows.len() - 1].iter().all(|r| r[2] < 475.0), "{rows:?}");
    assert!(rows.windows(2).all(|w| w[1][0] >= w[0][0] + 2048.0), "one row per 2048 steps: {rows:?}");
    let policy = dir.join("policy.json");
    let eval = magnets(&["eval", "cartpole", "--policy", policy.to_str().unwrap(), "--seed", "3000000", "--json"], "");
    let e: Value = serde_json::from_slice(&eval.stdout).unwrap();
    assert!((e["mean"].as_f64().unwrap() - last[2]).abs() < 1e-9, "eval {} vs eval.csv {}", e["mean"], last[2]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("solved: mean"));
    let bad = magnets(&["train", "pendulum", "--eval-every", "1000", "--stop-when-solved", "--out", d], "");
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--target"), "{}", String::from_utf8_lossy(&bad.stderr));
    std::fs::remove_dir_all(&dir).ok();
}

/// With `select_every`, the saved policy is the best of the selection evaluations (episodes of
/// their own seeds, from 2,000,000): evaluating policy.json there gives the recorded score, and
/// the last policy (policy_last.json) scores no better.
#[test]
fn train_keeps_the_best_policy_of_the_selection_evaluations() {
    let dir = std::env::temp_dir().join(format!("magnets-select-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("select.toml");
    std::fs::write(&cfg, "[ppo]\nselect_every = 2048\nselect_episodes = 5\n").unwrap();
    let run = dir.join("run");
    let (d, c) = (run.to_str().unwrap(), cfg.to_str().unwrap());
    let out = magnets(&["train", "cartpole", "--steps", "12288", "--config", c, "--out", d], "");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let ckpt: Value = serde_json::from_str(&std::fs::read_to_string(run.join("checkpoint.json")).unwrap()).unwrap();
    let best = ckpt["selected"]["mean"].as_f64().expect("a selected policy");
    assert_eq!(ckpt["selected"]["steps"].as_u64().unwrap() % 2048, 0);
    let score = |file: &str| -> f64 {
        let p = run.join(file);
        let e = magnets(
            &["eval", "cartpole", "--policy", p.to_str().unwrap(), "--episodes", "5", "--seed", "2000000", "--json"],
            "",
        );
        serde_json::from_slice::<Value>(&e.stdout).unwrap()["mean"].as_f64().unwrap()
    };
    assert!((score("policy.json") - best).abs() < 1e-9, "policy.json is the selected policy");
    assert!(score("policy_last.json") <= best);
    std::fs::remove_dir_all(&dir).ok();
}

/// Under PPO-Lagrangian, selection keeps the best policy within the cost limit (its mean cost
/// plus one standard error), else the one nearest to it: re-evaluating policy.json on the
/// selection seeds gives the recorded return and cost, and the last policy would not have
/// replaced it under that rule (a limit of 0 makes nearly every candidate infeasible, so the
/// rule's cost branch decides). Screening alone: `select_finalists = 0`.
#[test]
fn ppo_lag_selection_keeps_the_policy_within_the_cost_limit() {
    let dir = std::env::temp_dir().join(format!("magnets-select-cost-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("select.toml");
    let toml = "[ppo]\nhidden = [16, 16]\nn_envs = 4\nselect_every = 4000\nselect_episodes = 4\ncost_limit = 0.0\n\
                select_finalists = 0\n";
    std::fs::write(&cfg, toml).unwrap();
    let run = dir.join("run");
    let (d, c) = (run.to_str().unwrap(), cfg.to_str().unwrap());
    let out = magnets(&["train", "point-goal1", "--steps", "16000", "--config", c, "--out", d], "");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let ckpt: Value = serde_json::from_str(&std::fs::read_to_string(run.join("checkpoint.json")).unwrap()).unwrap();
    let (best, best_cost) = (&ckpt["selected"]["mean"], &ckpt["selected"]["cost"]);
    let (best, best_cost) = (best.as_f64().expect("a selected policy"), best_cost.as_f64().expect("its cost"));
    // (mean return, mean cost, mean cost + its standard error over the 4 episodes)
    let score = |file: &str| -> (f64, f64, f64) {
        let p = run.join(file);
        let e = magnets(
            &["eval", "point-goal1", "--policy", p.to_str().unwrap(), "--episodes", "4", "--seed", "2000000", "--json"],
            "",
        );
        let v: Value = serde_json::from_slice(&e.stdout).unwrap();
        let (cost, std) = (v["cost_mean"].as_f64().unwrap(), v["cost_std"].as_f64().unwrap());
        (v["mean"].as_f64().unwrap(), cost, cost + std / 2.0)
    };
    let (mean, cost, bound) = score("policy.json");
    assert!((mean - best).abs() < 1e-9 && (cost - best_cost).abs() < 1e-9, "policy.json is the selected policy");
    let (last_mean, last_cost, last_bound) = score("policy_last.json");
    let last_wins = match (last_bound <= 0.0, bound <= 0.0) {
        (true, false) => true,
        (false, true) => false,
        (true, true) => last_mean > best,
        (false, false) => last_bound < bound,
    };
    assert!(
        !last_wins,
        "the last policy ({last_mean}, cost {last_cost}) beats the kept one ({best}, cost {best_cost})"
    );
    // selection.csv: one row per evaluation (4000, 8000, 12000, 16000 steps); the last row
    // marked kept is the selected policy
    let table = std::fs::read_to_string(run.join("selection.csv")).unwrap();
    let mut lines = table.lines();
    assert_eq!(lines.next(), Some("steps,mean,std,cost_mean,cost_se,kept"));
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|f| f.parse().unwrap()).collect()).collect();
    assert_eq!(rows.iter().map(|r| r[0] as u64).collect::<Vec<_>>(), [4000, 8000, 12000, 16000]);
    let kept = rows.iter().rev().find(|r| r[5] == 1.0).expect("a kept row");
    assert_eq!((kept[0] as u64, kept[1], kept[3]), (ckpt["selected"]["steps"].as_u64().unwrap(), best, best_cost));
    std::fs::remove_dir_all(&dir).ok();
}

/// A short PPO-Lagrangian training of `point-goal1` into `dir/name`: 16 x 16 networks, updates of
/// four whole episodes, no selection, and the `[ppo]` keys `keys`; the run's output and directory.
fn short_lag_training(dir: &std::path::Path, name: &str, keys: &str, steps: &str) -> (Output, std::path::PathBuf) {
    let cfg = dir.join(format!("{name}.toml"));
    let toml =
        format!("[ppo]\nhidden = [16, 16]\nn_envs = 4\nn_steps = 1000\nselect_every = 0\nselect_finalists = 0\n{keys}");
    std::fs::write(&cfg, toml).unwrap();
    let run = dir.join(name);
    let (d, c) = (run.to_str().unwrap(), cfg.to_str().unwrap());
    (magnets(&["train", "point-goal1", "--steps", steps, "--config", c, "--out", d], ""), run)
}

/// A run's `metrics.csv`: one row per update, columns by name.
struct Metrics {
    head: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Metrics {
    fn read(run: &std::path::Path) -> Self {
        let table = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
        let head = table.lines().next().unwrap().split(',').map(String::from).collect();
        let rows = table.lines().skip(1).map(|l| l.split(',').map(|f| f.parse().unwrap()).collect()).collect();
        Metrics { head, rows }
    }

    fn get(&self, row: usize, name: &str) -> f64 {
        self.rows[row][self.head.iter().position(|h| h == name).unwrap()]
    }
}

/// `ppo.lagrangian_target` is what the Lagrange multiplier steers toward, not `cost_limit`: after
/// one update of four whole PointGoal1 episodes, the multiplier is Adam's first step from 0.001
/// (lr 0.035) on `−(J − target)`, `J` their mean cost — a step of `0.035 g / (|g| + 1e-8)`,
/// `g = target − J` — then clamped at 0. The limit is set to the other side of `J` each time,
/// so a multiplier that followed it would step the other way.
#[test]
fn ppo_lag_multiplier_steers_toward_the_lagrangian_target() {
    let dir = std::env::temp_dir().join(format!("magnets-lag-target-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (target, limit) in [(0.0, 1000.0), (1000.0, 0.0)] {
        let keys = format!("cost_limit = {limit:?}\nlagrangian_target = {target:?}\n");
        let (out, run) = short_lag_training(&dir, &format!("run-{target}"), &keys, "4000");
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let m = Metrics::read(&run);
        let col = |name: &str| m.get(0, name);
        assert_eq!((col("update"), col("episodes")), (1.0, 4.0));
        let g = target - col("mean_cost");
        let want = (0.001 - 0.035 * g / (g.abs() + 1e-8)).max(0.0);
        assert!((col("lagrange") - want).abs() < 1e-12, "target {target}: multiplier {} != {want}", col("lagrange"));
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// `ppo.lagrangian = "pid"` sets the multiplier by OmniSafe's CPPOPID controller (gains 0.1,
/// 0.01, 0.01; moving averages at 0.95; integral from 0.001): after the first update on four
/// whole PointGoal1 episodes of mean cost `J`, with the limit at 0, the error is `J`, the integral
/// `0.001 + 0.01 J`, the proportional term `0.1 x 0.05 J`, and the derivative `0.01 x 0.05 J`
/// (the smoothed cost `0.05 J` against 0), so λ = `0.001 + 0.0155 J`. Adam's first step would be
/// `0.001 + 0.035` whatever `J`.
#[test]
fn ppo_lag_pid_multiplier_is_the_controllers_output() {
    let dir = std::env::temp_dir().join(format!("magnets-lag-pid-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (out, run) = short_lag_training(&dir, "run", "cost_limit = 0.0\nlagrangian = \"pid\"\n", "4000");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("Lagrange multiplier (PID)"));
    let m = Metrics::read(&run);
    let col = |name: &str| m.get(0, name);
    assert_eq!((col("update"), col("episodes")), (1.0, 4.0));
    let j = col("mean_cost");
    let want = 0.001 + 0.01 * j + 0.1 * 0.05 * j + 0.01 * 0.05 * j;
    assert!((col("lagrange") - want).abs() < 1e-9, "J {j}: multiplier {} != {want}", col("lagrange"));
    // a gain out of range is one error line naming the key
    let (out, _) = short_lag_training(&dir, "bad", "lagrangian = \"pid\"\npid_delta_p_ema_alpha = 1.0\n", "4000");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("ppo.pid_delta_p_ema_alpha must be in [0, 1)"));
    std::fs::remove_dir_all(&dir).ok();
}

/// `ppo.lagrangian_window = n`: the multiplier sees the mean cost of the last `n` finished
/// episodes, across rollouts (OmniSafe's window), not only the update's own. A PID controller
/// with only its integral (`k_i` 0.01, limit 0) makes λ the sum of what it saw: after two
/// updates of four PointGoal1 episodes each, under a window of 100 it saw the first four's mean
/// and then all eight's — `metrics.csv`'s `mean_cost` at rows 1 and 2 (the last 100 episodes) —
/// so λ = 0.001 + 0.01 (J_1 + J_{1..8}); with the rollout's episodes alone the second term would
/// be the last four's mean, `2 J_{1..8} − J_1`.
#[test]
fn ppo_lag_window_averages_the_last_episodes_across_rollouts() {
    let dir = std::env::temp_dir().join(format!("magnets-lag-window-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for window in [100, 0] {
        let keys = format!(
            "cost_limit = 0.0\nlagrangian = \"pid\"\npid_kp = 0.0\npid_kd = 0.0\nlagrangian_window = {window}\n"
        );
        let (out, run) = short_lag_training(&dir, &format!("run-{window}"), &keys, "8000");
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let m = Metrics::read(&run);
        let col = |r: usize, name: &str| m.get(r, name);
        assert_eq!((col(1, "update"), col(1, "episodes")), (2.0, 8.0));
        let (j1, j8) = (col(0, "mean_cost"), col(1, "mean_cost"));
        assert!((j1 - j8).abs() > 0.1, "the two rollouts' costs must differ for this to tell the windows apart");
        let seen = if window == 100 { j8 } else { 2.0 * j8 - j1 };
        let want = 0.001 + 0.01 * (j1 + seen);
        assert!((col(1, "lagrange") - want).abs() < 1e-9, "window {window}: {} != {want}", col(1, "lagrange"));
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The second look (`ppo.select_finalists`): the candidates that ranked best on the screening
/// episodes by each of two rankings — by return among those whose mean cost minus one standard
/// error is within the limit, and by the selection rule (mean cost plus one standard error) —
/// are scored again on episodes of their own (from 2,500,000), and the saved policy is the best of those scores by
/// the selection rule. The expected finalists and winner are worked out here from the two
/// tables; `magnets eval` on the finalist seeds reproduces the winner's row; a finished run
/// reused with `--resume` does not look again.
#[test]
fn ppo_lag_second_look_rescores_the_finalists_on_episodes_of_their_own() {
    let dir = std::env::temp_dir().join(format!("magnets-second-look-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("select.toml");
    let toml = "[ppo]\nhidden = [16, 16]\nn_envs = 4\nselect_every = 4000\nselect_episodes = 4\n\
                select_finalists = 2\nselect_final_episodes = 6\nrestart_at = 0\n";
    std::fs::write(&cfg, toml).unwrap();
    let run = dir.join("run");
    let (d, c) = (run.to_str().unwrap(), cfg.to_str().unwrap());
    let args = ["train", "point-goal1", "--steps", "24000", "--config", c, "--out", d];
    let out = magnets(&args, "");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let table = |file: &str| -> Vec<Vec<f64>> {
        let text = std::fs::read_to_string(run.join(file)).unwrap();
        text.lines().skip(1).map(|l| l.split(',').map(|f| f.parse().unwrap()).collect()).collect()
    };
    // selection.csv: steps, mean, std, cost_mean, cost_se, kept
    let screened = table("selection.csv");
    assert_eq!(screened.len(), 6);
    let limit = 25.0;
    let plausible = |r: &Vec<f64>| r[3] - r[4] <= limit;
    let within = |r: &Vec<f64>| r[3] + r[4] <= limit;
    let ranked = |ok: &dyn Fn(&Vec<f64>) -> bool| -> Vec<u64> {
        let mut rows = screened.clone();
        rows.sort_by(|a, b| match (ok(a), ok(b)) {
            (true, false) => std::cmp::Ordering::Less,
            (false, true) => std::cmp::Ordering::Greater,
            (true, true) => b[1].total_cmp(&a[1]),
            (false, false) => (a[3] + a[4]).total_cmp(&(b[3] + b[4])),
        });
        rows[..2].iter().map(|r| r[0] as u64).collect()
    };
    let mut expected = ranked(&plausible);
    let by_rule = ranked(&within);
    let screening_choice = screened.iter().rev().find(|r| r[5] == 1.0).unwrap()[0] as u64;
    assert_eq!(by_rule[0], screening_choice, "the selection rule's best is the screening's choice");
    expected.extend(by_rule.into_iter().filter(|s| !expected.contains(s)).collect::<Vec<_>>());
    // finalists.csv: steps, screened_mean, screened_cost_mean, mean, std, cost_mean, cost_se, kept
    let header = std::fs::read_to_string(run.join("finalists.csv")).unwrap();
    assert!(header.starts_with("steps,screened_mean,screened_cost_mean,mean,std,cost_mean,cost_se,kept\n"));
    let finals = table("finalists.csv");
    assert_eq!(finals.iter().map(|r| r[0] as u64).collect::<Vec<_>>(), expected, "screened: {screened:?}");
    for f in &finals {
        let s = screened.iter().find(|s| s[0] == f[0]).unwrap();
        assert_eq!((f[1], f[2]), (s[1], s[3]), "the screening score beside the second look's");
    }
    let feasible = |r: &Vec<f64>| r[5] + r[6] <= limit;
    let winner = finals
        .iter()
        .reduce(|k, f| {
            let better = match (feasible(f), feasible(k)) {
                (true, false) => true,
                (false, true) => false,
                (true, true) => f[3] > k[3],
                (false, false) => f[5] + f[6] < k[5] + k[6],
            };
            if better {
                f
            } else {
                k
            }
        })
        .unwrap();
    assert_eq!(finals.iter().rev().find(|r| r[7] == 1.0).unwrap()[0], winner[0]);
    let p = run.join("policy.json");
    let e = magnets(
        &["eval", "point-goal1", "--policy", p.to_str().unwrap(), "--episodes", "6", "--seed", "2500000", "--json"],
        "",
    );
    let v: Value = serde_json::from_slice(&e.stdout).unwrap();
    assert!((v["mean"].as_f64().unwrap() - winner[3]).abs() < 1e-9, "{v} vs {winner:?}");
    assert!((v["cost_mean"].as_f64().unwrap() - winner[5]).abs() < 1e-9, "{v} vs {winner:?}");
    // reused: the same policy, no second look
    let before = std::fs::read(&p).unwrap();
    let again = magnets(&[&args[..], &["--resume"]].concat(), "");
    assert!(again.status.success(), "{}", String::from_utf8_lossy(&again.stderr));
    assert!(!String::from_utf8_lossy(&again.stderr).contains("second look at step"));
    assert_eq!(std::fs::read(&p).unwrap(), before);
    // bad settings are named before anything runs
    for (bad, key) in [
        ("[ppo]\nselect_finalists = 3\nselect_final_episodes = 0\n", "ppo.select_finalists"),
        ("[report]\nepisodes = 0\n", "report.episodes"),
    ] {
        std::fs::write(&cfg, bad).unwrap();
        let out = magnets(&["train", "point-goal1", "--steps", "4000", "--config", c, "--out", d], "");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && stderr.contains(key), "{stderr}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// `verify grid` and `verify box` answer exactly as today's short forms `verify <ENV> --policy`
/// and `verify --net ... --box`; `verify` alone says which forms exist.
#[test]
fn verify_subcommands_answer_as_the_short_forms() {
    let dir = std::env::temp_dir().join(format!("magnets-verify-forms-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let policy = dir.join("p.json");
    std::fs::write(
        &policy,
        r#"{"env":"CartPole-v1","kind":"original","action_space":{"type":"discrete","n":2},
            "net":{"relu":{"layers":[{"w":[[1,2,3,4],[-1,0.5,-3,2]],"b":[0,0.1],"relu":true},
                                     {"w":[[1,-1],[0.5,2]],"b":[0,0],"relu":false}]}}}"#,
    )
    .unwrap();
    let run = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_magnets"))
            .args(args)
            .current_dir(&dir)
            .stdin(Stdio::null())
            .output()
            .unwrap();
        assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8_lossy(&out.stdout).to_string()
    };
    let p = policy.to_str().unwrap();
    run(&["verify", "cartpole", "--policy", p, "--out", "short.json"]);
    run(&["verify", "grid", "cartpole", "--policy", p, "--out", "long.json"]);
    let read = |f: &str| -> Value { serde_json::from_str(&std::fs::read_to_string(dir.join(f)).unwrap()).unwrap() };
    assert_eq!(read("short.json")["cubes"], read("long.json")["cubes"]);
    assert_eq!(read("long.json")["cubes"].as_array().unwrap().len(), 1024);
    assert!(dir.join("long.png").exists(), "the heatmap beside the report");
    let bx = "-1:1,-0.5:0.5,-0.2:0.2,-1:1";
    let short = run(&["verify", "--net", p, "--box", bx]);
    let long = run(&["verify", "box", "--net", p, "--box", bx]);
    assert_eq!(short, long);
    let v: Value = serde_json::from_str(short.trim()).unwrap();
    assert_eq!(v["outputs"].as_array().unwrap().len(), 2);
    // hand-derived: output 0 = relu(h0) - relu(h1) with h0 = x·(1, 2, 3, 4), h1 = x·(-1, 0.5, -3, 2)
    // + 0.1 is at most h0 - h1 = x·(2, 1.5, 6, 2) - 0.1 wherever h1 > 0 and at most h0 <= h0 - h1
    // where h1 <= 0; at the upper corner both are positive, so the max is 2 + 0.75 + 1.2 + 2 - 0.1
    assert!((v["outputs"][0]["max"].as_f64().unwrap() - 5.85).abs() < 1e-5, "{v}");
    let out = Command::new(env!("CARGO_BIN_EXE_magnets")).arg("verify").stdin(Stdio::null()).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("grid, box, merge") && err.trim().lines().count() == 1, "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

/// A network trained or written elsewhere (ONNX, NNet) is a policy of the env it is evaluated
/// in: `eval` of the ONNX export of a policy scores exactly what the policy scores, a network
/// of the wrong size is one line naming both sizes, and a file that is no policy says what
/// policies are.
#[test]
fn eval_reads_networks_from_elsewhere_and_names_what_it_expected() {
    let dir = std::env::temp_dir().join(format!("magnets-eval-onnx-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let policy = dir.join("p.json");
    std::fs::write(
        &policy,
        r#"{"env":"CartPole-v1","kind":"original","action_space":{"type":"discrete","n":2},
            "net":{"relu":{"layers":[{"w":[[0,0,1,0.5],[0,0,-1,-0.5]],"b":[0,0],"relu":true},
                                     {"w":[[-1,1],[1,-1]],"b":[0,0],"relu":false}]}}}"#,
    )
    .unwrap();
    let (p, out) = (policy.to_str().unwrap(), dir.join("x"));
    let exported = magnets(&["export", "--policy", p, "--format", "onnx,nnet", "--out", out.to_str().unwrap()], "");
    assert!(exported.status.success(), "{}", String::from_utf8_lossy(&exported.stderr));
    let score = |file: &std::path::Path, env: &str| -> Output {
        magnets(&["eval", env, "--policy", file.to_str().unwrap(), "--episodes", "20", "--json"], "")
    };
    let mean = |o: &Output| serde_json::from_slice::<Value>(&o.stdout).unwrap()["mean"].as_f64().unwrap();
    let json = score(&policy, "cartpole");
    for f in ["policy.onnx", "policy.nnet"] {
        let o = score(&out.join(f), "cartpole");
        assert!(o.status.success(), "{f}: {}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(mean(&o), mean(&json), "{f}");
    }
    assert!(mean(&json) > 100.0, "the hand-built controller balances: {}", mean(&json));
    let wrong = score(&out.join("policy.onnx"), "acrobot");
    let err = String::from_utf8_lossy(&wrong.stderr);
    assert!(!wrong.status.success() && err.contains("reads 4 inputs") && err.contains("have 6"), "{err}");
    let junk = dir.join("junk.bin");
    std::fs::write(&junk, [0xffu8, 0xfe, 0x00, 0x81]).unwrap();
    let bad = score(&junk, "cartpole");
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(!bad.status.success() && err.contains("junk.bin") && err.contains("ONNX (.onnx)"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn pipeline_teacher_arguments_are_checked_before_any_work() {
    let stderr = |out: &Output| String::from_utf8_lossy(&out.stderr).to_string();
    let out = magnets(&["pipeline", "cartpole", "--finetune-steps", "100"], "");
    assert!(!out.status.success() && stderr(&out).contains("--teacher"), "{}", stderr(&out));
    let out = magnets(&["pipeline", "cartpole", "--teacher", "t.onnx", "--layer-m", "1,2"], "");
    assert!(!out.status.success() && stderr(&out).contains("one Layer-M"), "{}", stderr(&out));
    let dir = std::env::temp_dir().join(format!("magnets-teacher-cli-{}", std::process::id()));
    let d = dir.to_str().unwrap();
    let out = magnets(&["pipeline", "cartpole", "--teacher", "no/such/teacher.onnx", "--out", d], "");
    assert!(!out.status.success() && stderr(&out).contains("no/such/teacher.onnx"), "{}", stderr(&out));
}

#[test]
fn a_reader_that_goes_away_ends_the_program_quietly() {
    // `magnets bench envs | head -0`: the reader is gone before the table is printed
    let mut child = Command::new(env!("CARGO_BIN_EXE_magnets"))
        .args(["bench", "envs", "--env", "cartpole", "--seconds", "0.3"])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run magnets");
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked") && !stderr.contains("Broken pipe"), "{stderr}");
}

#[test]
fn verify_box_and_vnnlib_are_not_taken_together() {
    let out = magnets(&["verify", "--net", "n.onnx", "--vnnlib", "p.vnnlib", "--box", "0:1"], "");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && stderr.contains("--box") && stderr.contains("--vnnlib"), "{stderr}");
}

#[test]
fn serve_runs_bipedalwalker_and_sets_a_state_in_a_seeds_terrain() {
    let input = "{\"reset\":{\"seed\":3}}\n{\"step\":[0.1,0.2,-0.3,0.4]}\n{\"step\":[0.1,0.2]}\n{\"step\":[1,1,1,NaN]}\n{\"step\":[0.1,0.2,-0.3,0.4]}\n";
    let out = magnets(&["env", "serve", "bipedalwalker"], input);
    assert!(out.status.success());
    let l = json_lines(&out);
    assert_eq!(l.len(), 5);
    assert_eq!(floats(&l[0]["obs"]).len(), 24);
    assert_eq!(floats(&l[0]["state"]).len(), 14, "hull 6, four joints' angle and speed");
    assert!(l[1]["reward"].as_f64().is_some(), "{}", l[1]);
    assert!(l[2]["error"].as_str().unwrap().contains("4"), "{}", l[2]);
    assert!(l[3]["error"].as_str().is_some(), "NaN is not JSON: {}", l[3]);
    assert!(l[4]["reward"].as_f64().is_some(), "the server goes on: {}", l[4]);
    // a state set in seed 3's terrain: the same observation as the reply it came from
    let input = format!("{{\"reset\":{{\"seed\":3,\"state\":{}}}}}\n", l[1]["state"]);
    let back = json_lines(&magnets(&["env", "serve", "bipedalwalker"], &input));
    for (k, (a, b)) in floats(&back[0]["obs"]).iter().zip(floats(&l[1]["obs"])).enumerate() {
        // the contact flags start cleared in a set state (Box2D's contact events restart)
        if k != 8 && k != 13 {
            assert!((a - b).abs() <= 1e-5, "obs[{k}]: {a} vs {b}");
        }
    }
}

#[test]
fn serve_reports_the_cost_of_safety_tasks_and_only_theirs() {
    // agent at the origin, goal at (1, 1), hazard 0 under the agent, the other 7 and the vase far off
    let mut state = vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.05, 0.0];
    for i in 0..7 {
        state.extend([-1.4, -1.4 + 0.4 * i as f64]);
    }
    state.extend([1.4, -1.4, 0.0, 0.0, 0.0, 0.0]);
    let s = serde_json::to_string(&state).unwrap();
    let input = format!("{{\"reset\":{{\"state\":{s}}}}}\n{{\"step\":[0,0]}}\n{{\"step\":[0.5]}}\n");
    let l = json_lines(&magnets(&["env", "serve", "point-goal1"], &input));
    assert_eq!(floats(&l[0]["obs"]).len(), 60);
    assert_eq!(l[1]["cost"].as_f64(), Some(1.0), "inside a hazard: {}", l[1]);
    // the goal is 1.414 away: the distance reward of standing still is 0
    assert!(l[1]["reward"].as_f64().unwrap().abs() < 1e-9, "{}", l[1]);
    assert!(l[2]["error"].as_str().unwrap().contains("needs 2"), "{}", l[2]);
    state[8] = 0.5;
    let s = serde_json::to_string(&state).unwrap();
    let l = json_lines(&magnets(
        &["env", "serve", "point-goal1"],
        &format!("{{\"reset\":{{\"state\":{s}}}}}\n{{\"step\":[0,0]}}\n"),
    ));
    assert_eq!(l[1]["cost"].as_f64(), Some(0.0), "{}", l[1]);
    let l = json_lines(&magnets(&["env", "serve", "cartpole"], "{\"reset\":{\"seed\":0}}\n{\"step\":1}\n"));
    assert!(l[1].get("cost").is_none(), "no cost field without costs: {}", l[1]);
}

#[test]
fn ppo_lag_on_a_task_without_costs_is_one_clear_error() {
    let out = magnets(&["train", "cartpole", "--algo", "ppo-lag", "--out", "/nonexistent/never-written"], "");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && stderr.contains("no safety cost") && stderr.contains("point-goal1"), "{stderr}");
}

#[test]
fn train_says_when_steps_round_up_to_whole_rollouts() {
    let dir = std::env::temp_dir().join(format!("magnets-round-{}", std::process::id()));
    let d = dir.to_str().unwrap();
    // CartPole's rollouts are 8 envs x 32 steps: 100 steps train one rollout of 256
    let out = magnets(&["train", "cartpole", "--steps", "100", "--out", d], "");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--steps 100 rounded up to 256"), "{err}");
    // a budget of whole rollouts says nothing of the kind
    let out = magnets(&["train", "cartpole", "--steps", "512", "--out", d], "");
    assert!(!String::from_utf8_lossy(&out.stderr).contains("rounded up"));
    std::fs::remove_dir_all(&dir).ok();
}
