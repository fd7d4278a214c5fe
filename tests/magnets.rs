//! MAGNets: dead-neuron removal and distillation against a hand-built modified policy whose
//! Layer-M neurons are known functions; the pipeline's summary on a tiny budget.

use magnets::distill::{aggregate, collect, fit_magnets, magnets_policy, Episodes, MagnetsConfig};
use magnets::envs::{make, Space};
use magnets::nn::{Dense, ReluNet};
use magnets::policy::{PolicyFile, PolicyKind, PolicyNet};
use std::path::Path;

/// A CartPole "modified policy" built by hand: Layer-M neurons
/// h0 = relu(theta + 0.5 theta_dot + 0.3), h1 = relu(-1) = 0 (dead), h2 = relu(0.5 x + 0.2 x_dot + 0.5),
/// head = [[1, 5, -1], [-1, 7, 1]] h + [0, 0.1].
fn hand_built_modified() -> PolicyFile {
    let first =
        Dense::new(vec![vec![0.0, 0.0, 1.0, 0.5], vec![0.0; 4], vec![0.5, 0.2, 0.0, 0.0]], vec![0.3, -1.0, 0.5], true)
            .unwrap();
    let eye = (0..3).map(|o| (0..3).map(|i| if i == o { 1.0 } else { 0.0 }).collect()).collect();
    let layer_m = Dense::new(eye, vec![0.0; 3], true).unwrap();
    let head = Dense::new(vec![vec![1.0, 5.0, -1.0], vec![-1.0, 7.0, 1.0]], vec![0.0, 0.1], false).unwrap();
    PolicyFile {
        env: "CartPole-v1".into(),
        kind: PolicyKind::Modified,
        action_space: Space::Discrete(2),
        layer_m: Some(3),
        net: PolicyNet::Relu(ReluNet::new(vec![first, layer_m, head]).unwrap()),
        log_std: None,
        live_neurons: None,
    }
}

fn config() -> MagnetsConfig {
    MagnetsConfig {
        layer_m: 3,
        magnet_size: 4,
        episodes_deterministic: 30,
        episodes_stochastic: 30,
        lr: 0.01,
        epochs: 1000,
        batch_size: 256,
        val_fraction: 0.2,
        min_states: 0,
        dagger_rounds: 0,
        dagger_episodes: 20,
        select_episodes: None,
        dagger_pool: 0,
    }
}

#[test]
fn dead_neurons_are_dropped_and_magnets_reproduce_the_policy() {
    let modified = hand_built_modified();
    let ds = collect(&modified, "CartPole-v1", Episodes::exactly(30, 30), 0).unwrap();
    assert!(ds.len() > 500, "{} states", ds.len());
    assert_eq!(ds.dead_neurons(), vec![1]);
    let d = fit_magnets(&modified, &ds, &config(), 0, |_, _| {}).unwrap();
    assert_eq!(d.live, vec![0, 2]);
    assert_eq!(d.magnets.nets().len(), 2);
    // the head keeps exactly the live columns and the bias
    assert_eq!(d.magnets.head().rows(), vec![vec![1.0, -1.0], vec![-1.0, 1.0]]);
    assert_eq!(d.magnets.head().biases(), &[0.0, 0.1]);
    for f in &d.fits {
        assert!(f.val_r2 > 0.99, "neuron {} R² {}", f.neuron, f.val_r2);
    }
    // against the hand-written formulas, on fresh states of the policy's own episodes
    let policy = magnets_policy(&modified, &d);
    let mut runner = policy.runner();
    let mut env = make("cartpole").unwrap();
    let mut worst: f32 = 0.0;
    for s in 0..20 {
        let o = env.reset(Some(5000 + s));
        let h0 = (o[2] + 0.5 * o[3] + 0.3).max(0.0);
        let h2 = (0.5 * o[0] + 0.2 * o[1] + 0.5).max(0.0);
        let want = [h0 - h2, -h0 + h2 + 0.1];
        let got = runner.outputs(&o);
        for k in 0..2 {
            worst = worst.max((got[k] - want[k]).abs());
        }
    }
    assert!(worst < 0.05, "MAGNets outputs differ from the policy's by {worst}");
    let agreement = d.agreement.expect("discrete actions have an agreement");
    assert!(agreement > 0.95, "action agreement {agreement}");
}

/// A CartPole policy that always pushes right (action 1): logits [0, 1].
fn always_right() -> PolicyFile {
    let head = Dense::new(vec![vec![0.0; 4], vec![0.0; 4]], vec![0.0, 1.0], false).unwrap();
    PolicyFile {
        kind: PolicyKind::Original,
        layer_m: None,
        net: PolicyNet::Relu(ReluNet::new(vec![head]).unwrap()),
        ..hand_built_modified()
    }
}

#[test]
fn the_dataset_grows_by_whole_episodes_until_it_has_min_states() {
    let modified = hand_built_modified();
    let episodes = Episodes { deterministic: 1, stochastic: 0, min_states: 3000 };
    let grown = collect(&modified, "CartPole-v1", episodes, 0).unwrap();
    // the reference: episodes e = 0, 1, ... stepped by hand with the hand-written policy
    // (argmax of [h0 - h2, -h0 + h2 + 0.1]) until one ends with 3000 states or more
    let mut env = make("cartpole").unwrap();
    let mut want: Vec<f32> = Vec::new();
    let mut e = 0;
    while want.len() < 4 * 3000 {
        let mut o = env.reset(Some(e));
        loop {
            want.extend_from_slice(&o);
            let h0 = (o[2] + 0.5 * o[3] + 0.3).max(0.0);
            let h2 = (0.5 * o[0] + 0.2 * o[1] + 0.5).max(0.0);
            let a = if -h0 + h2 + 0.1 > h0 - h2 { 1 } else { 0 };
            let s = env.step(magnets::envs::Action::Discrete(a)).unwrap();
            if s.terminated || s.truncated {
                break;
            }
            o = s.obs;
        }
        e += 1;
    }
    assert!(e > 1, "the test needs more than one episode to reach 3000 states");
    assert_eq!(grown.len(), want.len() / 4, "whole episodes, and none after the one that reached 3000");
    assert_eq!(grown.states, want);
}

#[test]
fn a_dataset_that_would_need_dagger_s_seeds_is_refused_by_name() {
    // the hand-written policy's CartPole episodes are short: 10,000 of them hold far fewer than
    // ten million states, so the dataset would run on into DAgger round 10's seeds
    let episodes = Episodes { deterministic: 1, stochastic: 0, min_states: 10_000_000 };
    let err = collect(&hand_built_modified(), "CartPole-v1", episodes, 0).unwrap_err().to_string();
    assert!(err.contains("after 10000 episodes from seed 0") && err.contains("magnets.min_states"), "{err}");
    // and a run seed near the report seeds: its first episode would be a report episode
    let episodes = Episodes { deterministic: 1, stochastic: 0, min_states: 0 };
    let err = collect(&hand_built_modified(), "CartPole-v1", episodes, magnets::seeds::REPORT_SEED).unwrap_err();
    assert!(err.to_string().contains("after 0 episodes"), "{err}");
}

/// The states of a CartPole episode stepped by hand with action 1 from `reset(seed)`, flat.
fn pushed_right_from(seed: u64) -> Vec<f32> {
    let mut env = make("cartpole").unwrap();
    let mut o = env.reset(Some(seed));
    let mut states = Vec::new();
    loop {
        states.extend_from_slice(&o);
        let s = env.step(magnets::envs::Action::Discrete(1)).unwrap();
        if s.terminated || s.truncated {
            return states;
        }
        o = s.obs;
    }
}

#[test]
fn targeted_dagger_adds_the_drivers_worst_episodes_of_its_pool() {
    let modified = hand_built_modified();
    let driver = always_right();
    let mut ds = collect(&modified, "CartPole-v1", Episodes::exactly(1, 0), 0).unwrap();
    let before = ds.len();
    aggregate(&modified, &driver, "CartPole-v1", 2, 6, 500, &mut ds).unwrap();
    // the reference: CartPole stepped by hand with action 1 from reset(500) .. reset(505); no
    // costs, so the worst are the two shortest (lowest return), shortest first, earlier seed
    // first on a tie
    let mut episodes: Vec<(usize, u64, Vec<f32>)> = Vec::new();
    for seed in 500..506 {
        let states = pushed_right_from(seed);
        episodes.push((states.len() / 4, seed, states));
    }
    episodes.sort_by_key(|(len, seed, _)| (*len, *seed));
    let lengths: Vec<usize> = episodes.iter().map(|e| e.0).collect();
    assert!(lengths[1] < lengths[5], "the pool's episodes must differ for the test to choose: {lengths:?}");
    let seeds: Vec<u64> = episodes[..2].iter().map(|e| e.1).collect();
    assert_ne!(
        seeds,
        [500, 501],
        "plain DAgger would add the same episodes: the test needs a pool whose worst are not its first"
    );
    let want: Vec<f32> = episodes[..2].iter().flat_map(|e| e.2.iter().copied()).collect();
    assert_eq!(&ds.states[before * 4..], &want[..]);
}

#[test]
fn dagger_records_the_drivers_states_with_the_modified_policys_labels() {
    let modified = hand_built_modified();
    let driver = always_right();
    let mut ds = collect(&modified, "CartPole-v1", Episodes::exactly(1, 0), 0).unwrap();
    let before = ds.len();
    aggregate(&modified, &driver, "CartPole-v1", 2, 0, 77, &mut ds).unwrap();
    // the reference: CartPole stepped by hand with action 1 from reset(77) and reset(78)
    let want: Vec<[f32; 4]> = [77, 78]
        .into_iter()
        .flat_map(pushed_right_from)
        .collect::<Vec<f32>>()
        .chunks(4)
        .map(|o| [o[0], o[1], o[2], o[3]])
        .collect();
    assert_eq!(ds.len() - before, want.len());
    for (k, w) in want.iter().enumerate() {
        let r = before + k;
        assert_eq!(&ds.states[r * 4..r * 4 + 4], &w[..], "state {k}");
        // labels: the hand-written Layer-M formulas
        let h0 = (w[2] + 0.5 * w[3] + 0.3).max(0.0);
        let h2 = (0.5 * w[0] + 0.2 * w[1] + 0.5).max(0.0);
        let got = &ds.activations[r * 3..r * 3 + 3];
        assert!((got[0] - h0).abs() < 1e-6 && got[1] == 0.0 && (got[2] - h2).abs() < 1e-6, "{got:?}");
        let out = &ds.action_outputs[r * 2..r * 2 + 2];
        assert!((out[0] - (h0 - h2)).abs() < 1e-5 && (out[1] - (-h0 + h2 + 0.1)).abs() < 1e-5, "{out:?}");
    }
}

#[test]
fn distilling_a_policy_without_layer_m_is_a_clear_error() {
    let mut p = hand_built_modified();
    p.layer_m = None;
    let e = collect(&p, "CartPole-v1", Episodes::exactly(1, 0), 0).unwrap_err().to_string();
    assert!(e.contains("no Layer-M"), "{e}");
}

#[test]
fn pipeline_on_a_tiny_budget_writes_a_complete_summary() {
    let dir = std::env::temp_dir().join(format!("magnets-pipeline-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("tiny.toml");
    std::fs::write(
        &cfg,
        "[ppo]\ntotal_steps = 512\nn_epochs = 2\n[magnets]\nepisodes_deterministic = 2\nepisodes_stochastic = 2\nepochs = 3\n\
         [verify]\nmax_boxes = 20\n",
    )
    .unwrap();
    let run = dir.join("run");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_magnets"))
        .args(["pipeline", "cartpole", "--seed", "3", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&run)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    for key in [
        "env",
        "seed",
        "layer_m",
        "magnet_size",
        "dead_neurons",
        "params_original",
        "params_magnets",
        "bytes_original",
        "bytes_magnets",
        "inference_ns_original",
        "inference_ns_magnets",
        "wall_s",
        "verify_cubes",
        "verify_s_magnets",
        "verify_s_original",
    ] {
        assert!(!s[key].is_null(), "summary.json lacks {key}");
    }
    for key in ["return_original", "return_modified", "return_magnets"] {
        assert_eq!(s[key]["episodes"], 100, "{key}");
        assert!(s[key]["mean"].as_f64().is_some() && s[key]["std"].as_f64().is_some(), "{key}");
    }
    assert_eq!(s["env"], "CartPole-v1");
    assert_eq!(s["verify_cubes"], 1024);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("verify_magnets.json")).unwrap()).unwrap();
    assert_eq!(report["cubes"].as_array().unwrap().len(), 1024);
    assert_eq!(s["seed"], 3);
    assert_eq!(s["bytes_magnets"].as_u64().unwrap(), 4 * s["params_magnets"].as_u64().unwrap());
    assert!(s["export"]["avr_magnets"].is_object(), "AVR profile or the line that says why not");
    assert_eq!(s["export"]["vnnlib_files"], 2048);
    if s["render"]["skipped"].is_null() {
        assert!(run.join("frames/frame_0000.png").exists() && run.join("episode.gif").exists());
        assert_eq!(
            s["render"]["frames"].as_u64(),
            std::fs::read_dir(run.join("frames")).ok().map(|d| d.count() as u64)
        );
    }
    for f in [
        "export/policy.py",
        "export/policy.c",
        "export/policy.h",
        "export/policy.rs",
        "export/policy.onnx",
        "export/policy.nnet",
        "export/vnnlib/instances.csv",
        "export/original/policy.c",
        "export/rounded/policy.py",
        "verify_magnets.png",
        "verify_original.png",
        "distill_fit.png",
        "reward_curve.png",
    ] {
        assert!(run.join(f).exists(), "{f} missing");
    }
    for f in ["original.json", "modified.json", "magnets.json", "summary.md", "config.toml"] {
        assert!(run.join(f).exists(), "{f} missing");
    }
    for f in ["original.json", "modified.json", "magnets.json"] {
        PolicyFile::load(&run.join(f)).unwrap();
    }
    assert!(String::from_utf8_lossy(&out.stdout).contains("| MAGNets (2x2) |"));
    // one note per stage, numbered out of the pipeline's own count, each stage timed
    let err = String::from_utf8_lossy(&out.stderr);
    let notes: Vec<&str> = err.lines().filter(|l| l.starts_with('[')).collect();
    let n = notes.len();
    for (k, line) in notes.iter().enumerate() {
        assert!(line.starts_with(&format!("[{}/{n}] ", k + 1)), "{line} (of {n}): {err}");
    }
    assert!(notes[0].contains("train original") && notes[n - 1].contains("render"), "{notes:?}");
    assert_eq!(s["wall_s"].as_object().unwrap().len(), n, "{}", s["wall_s"]);

    // run again into the same directory (as after an interruption): both trainings are this
    // run's, finished, so they are reused — the same policies, no training
    let pipeline = |config: &Path| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_magnets"))
            .args(["pipeline", "cartpole", "--seed", "3", "--config"])
            .arg(config)
            .arg("--out")
            .arg(&run)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8_lossy(&out.stderr).to_string()
    };
    let first: Vec<Vec<u8>> =
        ["original.json", "modified.json"].iter().map(|f| std::fs::read(run.join(f)).unwrap()).collect();
    let err = pipeline(&cfg);
    assert_eq!(err.matches("finished: reused").count(), 2, "{err}");
    for (f, bytes) in ["original.json", "modified.json"].iter().zip(&first) {
        assert_eq!(&std::fs::read(run.join(f)).unwrap(), bytes, "{f} changed when reused");
    }
    // another setting is another training: retrained, not reused
    let other = dir.join("other.toml");
    std::fs::write(&other, std::fs::read_to_string(&cfg).unwrap().replace("n_epochs = 2", "n_epochs = 3")).unwrap();
    let err = pipeline(&other);
    assert!(!err.contains("reused") && !err.contains("continued"), "{err}");
    assert_ne!(std::fs::read(run.join("original.json")).unwrap(), first[0], "n_epochs = 3 trains another policy");
    std::fs::remove_dir_all(&dir).unwrap();
}
