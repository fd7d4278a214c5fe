//! `table2` sliced and merged against the same table run whole, over units whose finished
//! run directories are given (hand-written summaries, so the expected cells are hand-derived);
//! and the table and baseline commands' bad input: one clear line, nothing written.

use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn magnets(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_magnets")).args(args).stdin(Stdio::null()).output().unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("magnets-tables-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

fn baseline_summary(env: &str, name: &str, seed: u64, ret: f64, constants: usize) -> Value {
    let stats = json!({ "mean": ret, "std": 0.0, "episodes": 100 });
    json!({
        "env": env, "baseline": name, "teacher": "original.json", "seed": seed, "return": stats,
        "size": { "nodes": constants, "constants": constants, "leaves": 1, "depth": 1 },
        "wall_s": 1.0, "teacher_return": stats, "fidelity": 1.0, "kept_round": 0, "rounds": []
    })
}

/// A finished unit: the pipeline's summary.json and both baselines' summaries. Returns are
/// `base + 10 * seed` for the original policy, +1 / +2 / -3 / -4 for the other rows.
fn finished_unit(runs: &Path, alias: &str, env: &str, seed: u64, base: f64) {
    let dir = runs.join(format!("{alias}-s{seed}"));
    let r = base + 10.0 * seed as f64;
    let stats = |v: f64| json!({ "mean": v, "std": 0.0, "episodes": 100, "mean_length": 1.0 });
    let s = json!({
        "env": env, "seed": seed,
        "return_original": stats(r), "return_modified": stats(r + 1.0), "return_magnets": stats(r + 2.0),
        "params_original": 4610, "params_modified": 4616, "params_magnets": 44,
    });
    for (sub, text) in [
        ("", s),
        ("viper", baseline_summary(env, "viper", seed, r - 3.0, 25)),
        ("pirl", baseline_summary(env, "pirl", seed, r - 4.0, 7)),
    ] {
        let d = dir.join(sub);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("summary.json"), text.to_string()).unwrap();
    }
}

fn ok(o: Output) -> Output {
    assert!(o.status.success(), "{}", stderr(&o));
    o
}

#[test]
fn two_slices_merged_equal_the_whole_table() {
    let root = scratch("merge");
    let runs = root.join("runs");
    for seed in [0, 1] {
        finished_unit(&runs, "cartpole", "CartPole-v1", seed, 480.0);
        finished_unit(&runs, "acrobot", "Acrobot-v1", seed, -90.0);
    }
    let r = runs.to_str().unwrap();
    let dir = |n: &str| root.join(n).to_str().unwrap().to_string();
    let common = ["table2", "--envs", "cartpole,acrobot", "--seeds", "0,1", "--runs", r];
    let with = |extra: &[&str]| -> Vec<String> {
        common.iter().map(|s| s.to_string()).chain(extra.iter().map(|s| s.to_string())).collect()
    };
    let args = |v: &Vec<String>| magnets(&v.iter().map(String::as_str).collect::<Vec<_>>());
    ok(args(&with(&["--out", &dir("whole")])));
    ok(args(&with(&["--out", &dir("a"), "--shard", "0/2"])));
    ok(args(&with(&["--out", &dir("b"), "--shard", "1/2"])));
    assert!(!root.join("a/table2.json").exists(), "a slice writes no table");
    ok(magnets(&["table2", "merge", &dir("a"), &dir("b"), "--out", &dir("merged")]));
    let whole = std::fs::read_to_string(root.join("whole/table2.json")).unwrap();
    let merged = std::fs::read_to_string(root.join("merged/table2.json")).unwrap();
    assert_eq!(whole, merged, "the merged table is the whole run's");
    assert!(root.join("merged/figure8.png").exists() && root.join("merged/table2.md").exists());

    // the cells, by hand: CartPole original 480 and 490 -> 485 ± 5; Acrobot PIRL -94, -84 -> -89 ± 5
    let t: Value = serde_json::from_str(&whole).unwrap();
    assert_eq!(t["envs"], json!(["CartPole-v1", "Acrobot-v1"]));
    let cell = |row: usize, env: usize| &t["rows"][row]["cells"][env];
    assert_eq!((cell(0, 0)["mean"].as_f64(), cell(0, 0)["std"].as_f64()), (Some(485.0), Some(5.0)));
    assert_eq!(t["rows"][4]["row"], "pirl");
    assert_eq!((cell(4, 1)["mean"].as_f64(), cell(4, 1)["std"].as_f64()), (Some(-89.0), Some(5.0)));
    assert_eq!(cell(3, 0)["paper"].as_f64(), Some(370.41), "the paper's VIPER CartPole");
    assert_eq!(cell(2, 0)["size"].as_f64(), Some(44.0));

    // a slice missing, a slice twice: errors naming the unit
    let out = magnets(&["table2", "merge", &dir("a"), "--out", &dir("m2")]);
    assert!(!out.status.success() && stderr(&out).contains("acrobot seed 0"), "{}", stderr(&out));
    let out = magnets(&["table2", "merge", &dir("a"), &dir("a"), &dir("b"), "--out", &dir("m3")]);
    assert!(!out.status.success() && stderr(&out).contains("cartpole seed 0 is in two slices"), "{}", stderr(&out));
    assert!(!root.join("m2/table2.json").exists() && !root.join("m3/table2.json").exists());
}

#[test]
fn bad_table_and_baseline_input_is_one_clear_line_and_writes_nothing() {
    let root = scratch("bad");
    let out_dir = root.join("out");
    let o = out_dir.to_str().unwrap();
    let lines = |out: &Output| stderr(out).lines().filter(|l| l.starts_with("Error") || l.starts_with("error")).count();

    let out = magnets(&["table2", "--envs", "cartpole", "--seeds", "0", "--shard", "2/2", "--out", o]);
    assert!(!out.status.success() && stderr(&out).contains("out of range"), "{}", stderr(&out));
    let out = magnets(&["table2", "--envs", "cartpol", "--out", o]);
    assert!(!out.status.success() && stderr(&out).contains("cartpol"), "{}", stderr(&out));
    let out = magnets(&["baseline", "dtree", "cartpole", "--teacher", "t.json", "--out", o]);
    assert!(!out.status.success() && stderr(&out).contains("unknown baseline 'dtree'"), "{}", stderr(&out));
    assert_eq!(lines(&out), 1, "{}", stderr(&out));

    // a CartPole teacher given for Acrobot; a depth of 0
    std::fs::create_dir_all(&root).unwrap();
    let teacher = root.join("cartpole.json");
    let layer = json!({ "w": [[0.0, 0.0, 0.0, 0.0], [0.1, 0.5, 1.0, 0.5]], "b": [0.0, 0.0], "relu": false });
    let policy = json!({ "env": "CartPole-v1", "kind": "imported", "action_space": { "type": "discrete", "n": 2 },
        "net": { "relu": { "layers": [layer] } } });
    std::fs::write(&teacher, policy.to_string()).unwrap();
    let t = teacher.to_str().unwrap();
    let out = magnets(&["baseline", "viper", "acrobot", "--teacher", t, "--out", o]);
    let e = stderr(&out);
    assert!(!out.status.success() && e.contains("CartPole-v1") && e.contains("Acrobot-v1"), "{e}");
    assert_eq!(lines(&out), 1, "{e}");
    let out = magnets(&["baseline", "pirl", "cartpole", "--teacher", t, "--depth", "0", "--out", o]);
    assert!(!out.status.success() && stderr(&out).contains("--depth must be at least 1"), "{}", stderr(&out));
    assert!(!out_dir.exists(), "nothing written on bad input");
}

#[test]
fn table8_rows_are_the_finished_sizes_with_the_papers_values() {
    let root = scratch("table8");
    let runs = root.join("runs");
    // Acrobot at M = 1: MAGNets of 6x6, 8x8, 10x10 returning -80, -75, -70 (modified -72)
    for (k, r) in [(6, -80.0), (8, -75.0), (10, -70.0)] {
        let d = runs.join(format!("acrobot-s0-m1-k{k}"));
        std::fs::create_dir_all(&d).unwrap();
        let stats = |v: f64| json!({ "mean": v, "std": 0.0, "episodes": 100, "mean_length": 1.0 });
        let s = json!({ "env": "Acrobot-v1", "seed": 0, "return_original": stats(-71.0), "return_modified": stats(-72.0),
            "return_magnets": stats(r), "params_original": 4803, "params_modified": 4679, "params_magnets": k * 10 });
        std::fs::write(d.join("summary.json"), s.to_string()).unwrap();
    }
    let out = root.join("out");
    ok(magnets(&[
        "table8",
        "--envs",
        "acrobot",
        "--seeds",
        "0",
        "--runs",
        runs.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    let rows: Value = serde_json::from_str(&std::fs::read_to_string(out.join("table8.json")).unwrap()).unwrap();
    let got: Vec<(u64, f64, f64, Option<f64>)> = rows
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            (
                r["magnet_size"].as_u64().unwrap(),
                r["magnets_mean"].as_f64().unwrap(),
                r["modified_mean"].as_f64().unwrap(),
                r["paper"].as_f64(),
            )
        })
        .collect();
    assert_eq!(
        got,
        vec![(6, -80.0, -72.0, Some(-78.86)), (8, -75.0, -72.0, Some(-76.82)), (10, -70.0, -72.0, Some(-70.34))]
    );
    let out = magnets(&["table8", "--envs", "cartpole", "--out", out.to_str().unwrap()]);
    assert!(!out.status.success() && stderr(&out).contains("no table8 sweep"), "{}", stderr(&out));
}

#[test]
fn a_sweeps_units_of_one_seed_share_their_trainings() {
    let root = scratch("share");
    std::fs::create_dir_all(&root).unwrap();
    let cfg = root.join("tiny.toml");
    std::fs::write(
        &cfg,
        "[ppo]\ntotal_steps = 512\nn_envs = 2\nn_steps = 128\nn_epochs = 1\nrestart_at = 0\n\
         [magnets]\nepisodes_deterministic = 1\nepisodes_stochastic = 1\nepochs = 2\ndagger_rounds = 0\n\
         [verify]\nmax_boxes = 4\n[reach]\npipeline_budget_s = 0.1\n[export]\navr_profile = false\n",
    )
    .unwrap();
    let (runs, out) = (root.join("runs"), root.join("out"));
    let o = ok(magnets(&[
        "table8",
        "--envs",
        "acrobot",
        "--seeds",
        "0",
        "--config",
        cfg.to_str().unwrap(),
        "--runs",
        runs.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    // the 6x6 unit trains both policies; 8x8 and 10x10 copy them from a finished sibling
    let err = stderr(&o);
    assert_eq!(err.matches("train-original copied from").count(), 2, "{err}");
    assert_eq!(err.matches("train-modified copied from").count(), 2, "{err}");
    assert_eq!(err.matches("finished: reused").count(), 4, "{err}");
    let read = |k: usize, f: &str| std::fs::read(runs.join(format!("acrobot-s0-m1-k{k}")).join(f)).unwrap();
    for k in [8, 10] {
        assert_eq!(read(k, "original.json"), read(6, "original.json"));
        assert_eq!(read(k, "modified.json"), read(6, "modified.json"));
        assert_ne!(read(k, "magnets.json"), read(6, "magnets.json"), "each unit distils its own size");
    }
    std::fs::remove_dir_all(&root).unwrap();
}
