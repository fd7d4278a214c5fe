//! Imitation (`pipeline --teacher`): DAgger from a teacher given as a bare network file into a
//! modified policy that keeps the teacher's return. The teachers are hand-written controllers
//! whose returns Gymnasium confirms (see each test), read the way an ONNX teacher is read.

use magnets::distill::{collect, split_modified, Episodes};
use magnets::imitate::{imitate, ImitationConfig, StudentShape};
use magnets::policy::{evaluate, PolicyFile, PolicyKind};
use magnets::seeds::REPORT_SEED;
use std::path::PathBuf;

/// A one-layer linear network file (rows `w`, zero bias) in a fresh temporary directory.
fn linear_net(name: &str, w: &[&[f32]]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("magnets-imitate-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("teacher.json");
    let layer = serde_json::json!({ "w": w, "b": vec![0.0f32; w.len()], "relu": false });
    std::fs::write(&path, serde_json::json!({ "layers": [layer] }).to_string()).unwrap();
    path
}

fn small() -> ImitationConfig {
    ImitationConfig {
        teacher_episodes: 4,
        rounds: 2,
        round_episodes: 4,
        epochs: 10,
        select_episodes: 5,
        ..ImitationConfig::default()
    }
}

#[test]
fn dagger_keeps_a_cartpole_controllers_return() {
    // push right when 0.1 x + 0.5 x' + theta + 0.5 theta' > 0: 500 on every one of 20
    // Gymnasium CartPole-v1 episodes (seeds 0..19), as checked with gymnasium itself
    let path = linear_net("cartpole", &[&[0.0, 0.0, 0.0, 0.0], &[0.1, 0.5, 1.0, 0.5]]);
    let (teacher, _) = PolicyFile::load_for(&path, "cartpole").unwrap();
    assert_eq!(teacher.kind, PolicyKind::Imported);
    let t = evaluate(&teacher, "CartPole-v1", 20, REPORT_SEED).unwrap();
    assert_eq!(t.mean, 500.0);
    let shape = StudentShape { hidden: &[32, 32], layer_m: 2, log_std: -0.5 };
    let done = imitate(&teacher, "CartPole-v1", &shape, &small(), 1, |_, _| {}).unwrap();
    assert_eq!(done.rounds.len(), 3);
    assert!(done.rounds.windows(2).all(|w| w[1].states > w[0].states), "every round adds the student's states");
    assert_eq!(done.policy.kind, PolicyKind::Modified);
    let (body, head) = split_modified(&done.policy).expect("a Layer-M policy the distillation takes");
    assert_eq!((body.out_dim(), head.out_dim()), (2, 2));
    assert!(done.fidelity > 0.9, "agreement with the teacher {}", done.fidelity);
    let s = evaluate(&done.policy, "CartPole-v1", 20, REPORT_SEED).unwrap();
    assert!(s.mean >= 0.95 * t.mean, "student {} against teacher {}", s.mean, t.mean);
}

#[test]
fn dagger_imitates_continuous_actions() {
    // MountainCarContinuous: push along the velocity (100 v, clipped to [-1, 1] as the runner
    // clips), the classic energy-pumping controller; it reaches the flag from every start
    let path = linear_net("mcc", &[&[0.0, 100.0]]);
    let (teacher, _) = PolicyFile::load_for(&path, "mountaincar-continuous").unwrap();
    let t = evaluate(&teacher, "MountainCarContinuous-v0", 10, REPORT_SEED).unwrap();
    assert!(t.mean > 80.0 && t.mean_length < 999.0, "the teacher reaches the flag: {t:?}");
    let shape = StudentShape { hidden: &[32, 32], layer_m: 2, log_std: -0.5 };
    let done = imitate(&teacher, "MountainCarContinuous-v0", &shape, &small(), 2, |_, _| {}).unwrap();
    assert!(done.fidelity < 0.2, "mean |action difference| {}", done.fidelity);
    let s = evaluate(&done.policy, "MountainCarContinuous-v0", 10, REPORT_SEED).unwrap();
    assert!(s.mean >= 0.95 * t.mean, "student {} against teacher {}", s.mean, t.mean);
    // the ONNX teacher has no log-std: the student gets the shape's, so the distillation
    // dataset's sampled episodes sample instead of repeating the deterministic ones
    assert_eq!(done.policy.log_std, Some(vec![-0.5]));
    let det = collect(&done.policy, "MountainCarContinuous-v0", Episodes::exactly(1, 0), 7).unwrap();
    let sampled = collect(&done.policy, "MountainCarContinuous-v0", Episodes::exactly(0, 1), 7).unwrap();
    assert_eq!(det.states[..2], sampled.states[..2], "both episodes start from reset(7)");
    assert_ne!(det.states, sampled.states, "the sampled episode follows other actions");
}

#[test]
fn bad_teacher_sizes_are_named() {
    let path = linear_net("bad", &[&[0.0, 0.0, 0.0], &[1.0, 0.0, 0.0]]);
    let err = PolicyFile::load_for(&path, "cartpole").unwrap_err().to_string();
    assert!(err.contains("reads 3 inputs") && err.contains("have 4"), "{err}");
}
