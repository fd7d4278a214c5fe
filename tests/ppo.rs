//! PPO pieces against hand-computed values, IR conversion against burn, reproducibility,
//! and a CartPole training run.

use burn::tensor::{Device, Tensor, TensorData};
use magnets::ppo::gae::gae;
use magnets::ppo::learner::LearnerState;
use magnets::ppo::loss::{categorical_logp, clipped_surrogate, gaussian_logp, sde_logp};
use magnets::ppo::model::{critic, to_vec, Actor, CriticNet};
use magnets::ppo::{PpoConfig, Trainer};
use magnets::seeds::stream as env_rng;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// Two envs, four steps. Env 0: an episode terminates at step 1, the next is truncated at
/// step 3 with final-observation value 2.0. Env 1 runs on. gamma 0.9, lambda 0.8.
#[test]
fn gae_matches_a_hand_computed_example() {
    // time-major [t][env]
    let rewards = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0];
    let values = [0.5, 0.0, 0.6, 0.0, 0.7, 0.0, 0.8, 0.0];
    // next_values: env 0 step 1 is terminal (9.0 must be ignored); step 3 bootstraps 2.0
    let next_values = [0.6, 0.0, 9.0, 0.0, 0.8, 0.0, 2.0, 0.0];
    let terminated = [false, false, true, false, false, false, false, false];
    let truncated = [false, false, false, false, false, false, true, false];
    let mut adv = [0.0f32; 8];
    let mut ret = [0.0f32; 8];
    gae(2, &rewards, &values, &next_values, &terminated, &truncated, 0.9, 0.8, &mut adv, &mut ret);
    // env 0: A3 = 1 + 0.9*2 - 0.8 = 2; A2 = (1 + 0.72 - 0.7) + 0.72*2 = 2.46;
    //        A1 = 1 - 0.6 = 0.4 (terminal); A0 = (1 + 0.54 - 0.5) + 0.72*0.4 = 1.328
    // env 1: delta = 1 every step: 1, 1.72, 2.2384, 2.611648 (backwards)
    let want_adv = [1.328, 2.611648, 0.4, 2.2384, 2.46, 1.72, 2.0, 1.0];
    for k in 0..8 {
        assert!(close(adv[k] as f64, want_adv[k], 1e-5), "adv[{k}] = {} want {}", adv[k], want_adv[k]);
        assert!(close(ret[k] as f64, want_adv[k] + values[k] as f64, 1e-5), "ret[{k}]");
    }
}

fn t1(v: &[f32], d: &Device) -> Tensor<1> {
    Tensor::from_data(TensorData::new(v.to_vec(), [v.len()]), d)
}

#[test]
fn clipped_surrogate_matches_a_hand_computed_example() {
    let d = Device::flex();
    // ratios 1.5, 0.5, 1.1; advantages 1, 1, -2; clip 0.2
    let logp = t1(&[1.5f32.ln(), 0.5f32.ln(), 1.1f32.ln()], &d);
    let (loss, kl, clip_frac) = clipped_surrogate(logp, t1(&[0.0; 3], &d), t1(&[1.0, 1.0, -2.0], &d), 0.2);
    // min(r A, clip(r) A) = [1.2, 0.5, -2.2] -> loss = -(-0.5 / 3)
    assert!(close(to_vec(loss)[0] as f64, 0.5 / 3.0, 1e-6));
    assert!(close(to_vec(clip_frac)[0] as f64, 2.0 / 3.0, 1e-6));
    let want_kl = ((0.5 - 1.5f64.ln()) + (-0.5 - 0.5f64.ln()) + (0.1 - 1.1f64.ln())) / 3.0;
    assert!(close(to_vec(kl)[0] as f64, want_kl, 1e-6));
}

#[test]
fn log_probabilities_match_hand_computed_values() {
    let d = Device::flex();
    let logits = Tensor::<2>::from_data(TensorData::new(vec![0.0f32, 3.0f32.ln()], [1, 2]), &d);
    let one_hot = Tensor::<2>::from_data(TensorData::new(vec![0.0f32, 1.0], [1, 2]), &d);
    let (logp, ent) = categorical_logp(logits, one_hot);
    assert!(close(to_vec(logp)[0] as f64, 0.75f64.ln(), 1e-6));
    assert!(close(to_vec(ent)[0] as f64, -(0.25 * 0.25f64.ln() + 0.75 * 0.75f64.ln()), 1e-6));
    // N(0, 2^2) x N(1, 0.5^2) at (2, 1.5): z = (1, 1)
    let means = Tensor::<2>::from_data(TensorData::new(vec![0.0f32, 1.0], [1, 2]), &d);
    let actions = Tensor::<2>::from_data(TensorData::new(vec![2.0f32, 1.5], [1, 2]), &d);
    let (logp, ent) = gaussian_logp(means, t1(&[2.0f32.ln(), 0.5f32.ln()], &d), actions);
    let h = 0.5 * (2.0 * std::f64::consts::PI).ln();
    assert!(close(to_vec(logp)[0] as f64, (-0.5 - 2f64.ln() - h) + (-0.5 - 0.5f64.ln() - h), 1e-5));
    assert!(close(to_vec(ent)[0] as f64, 2f64.ln() + 0.5f64.ln() + 2.0 * (0.5 + h), 1e-5));
}

/// gSDE with latent (1, 2) and noise std (0.5, 1.0) for one action: the action's variance is
/// 1 * 0.25 + 4 * 1 + 1e-6 = 4.250001 (SB3's epsilon), whatever the log-std row order.
#[test]
fn sde_log_probabilities_match_a_hand_computed_gaussian() {
    let d = Device::flex();
    let t2 = |v: Vec<f32>, r: usize, c: usize| Tensor::<2>::from_data(TensorData::new(v, [r, c]), &d);
    let (logp, ent) = sde_logp(
        t2(vec![0.0, 3.0], 2, 1),
        t2(vec![1.0, 2.0, 0.0, 0.0], 2, 2),
        t1(&[0.5f32.ln(), 0.0], &d),
        t2(vec![1.0, 3.0], 2, 1),
    );
    let h = 0.5 * (2.0 * std::f64::consts::PI).ln();
    let var = 4.250001f64;
    let lp = to_vec(logp);
    assert!(close(lp[0] as f64, -0.5 / var - 0.5 * var.ln() - h, 1e-5), "{}", lp[0]);
    // a zero latent leaves only the epsilon: the action at its mean is very likely
    assert!(close(lp[1] as f64, -0.5 * 1e-6f64.ln() - h, 1e-3), "{}", lp[1]);
    let want_ent = ((0.5 * var.ln() + 0.5 + h) + (0.5 * 1e-6f64.ln() + 0.5 + h)) / 2.0;
    assert!(close(to_vec(ent)[0] as f64, want_ent, 1e-4));
    // two actions: log-std is [L x A] row-major
    let (logp, _) = sde_logp(
        t2(vec![0.0, 0.0], 1, 2),
        t2(vec![1.0, 2.0], 1, 2),
        t1(&[0.0, 2.0f32.ln(), 0.0, 0.5f32.ln()], &d),
        t2(vec![1.0, 1.0], 1, 2),
    );
    // action 0: var 1 + 4 = 5; action 1: var 4 + 4 * 0.25 = 5
    let want = 2.0 * (-0.5 / 5.000001 - 0.5 * 5.000001f64.ln() - h);
    assert!(close(to_vec(logp)[0] as f64, want, 1e-5));
}

#[test]
fn gsde_on_discrete_actions_is_refused_naming_the_key() {
    let mut c = short_config("minibatch");
    c.use_sde = true;
    let e = Trainer::new("acrobot", &c, 0).err().expect("refused").to_string();
    assert!(e.contains("ppo.use_sde") && e.contains("discrete"), "{e}");
    let bad = toml::from_str::<PpoConfig>("critic_activation = \"sigmoid\"\n").err().expect("refused");
    assert!(bad.to_string().contains("sigmoid"), "{bad}");
}

#[test]
fn a_tanh_critic_in_the_ir_matches_burn() {
    let d = Device::flex();
    let mut rng = env_rng(5, 0);
    let c = critic(3, &[16, 16], true, &mut rng, &d);
    let states: Vec<f32> = (0..30).map(|i| ((i * 29 % 13) as f32 - 6.0) * 0.4).collect();
    let burn_out = to_vec(c.forward(Tensor::from_data(TensorData::new(states.clone(), [10, 3]), &d)));
    let mut ir = CriticNet::new(c.to_ir(None), true);
    let mut relu_ir = CriticNet::new(c.to_ir(None), false);
    let mut differs = false;
    for s in 0..10 {
        let v = ir.value(&states[s * 3..s * 3 + 3]);
        assert!((v - burn_out[s]).abs() <= 1e-5, "state {s}: {v} vs {}", burn_out[s]);
        differs |= (relu_ir.value(&states[s * 3..s * 3 + 3]) - v).abs() > 1e-3;
    }
    assert!(differs, "the tanh is applied (a linear reading gives other values)");
}

#[test]
fn ir_conversion_matches_burn_with_and_without_normalization() {
    let d = Device::flex();
    let mut rng = env_rng(3, 0);
    let actor = Actor::new(4, &[16, 8], 2, 3, None, &mut rng, &d);
    // non-zero biases so that the bias path is exercised
    let states: Vec<f32> = (0..40).map(|i| ((i * 37 % 17) as f32 - 8.0) * 0.3).collect();
    let mean = [0.5, -0.2, 0.1, 2.0];
    let std = [2.0, 0.5, 1.5, 3.0];
    let normalized: Vec<f32> =
        states.iter().enumerate().map(|(k, v)| ((*v as f64 - mean[k % 4]) / std[k % 4]) as f32).collect();
    let burn_out = to_vec(actor.mlp.forward(Tensor::from_data(TensorData::new(normalized.clone(), [10, 4]), &d)));
    let plain = actor.mlp.to_ir(None);
    let folded = actor.mlp.to_ir(Some((&mean, &std)));
    assert_eq!(plain.layers().len(), 4, "16, 8, Layer-M 2, head");
    for s in 0..10 {
        let a = plain.eval(&normalized[s * 4..s * 4 + 4]);
        let b = folded.eval(&states[s * 4..s * 4 + 4]);
        for o in 0..3 {
            let want = burn_out[s * 3 + o];
            assert!(
                (a[o] - want).abs() <= 1e-5 && (b[o] - want).abs() <= 1e-5,
                "state {s} output {o}: {} {} {want}",
                a[o],
                b[o]
            );
        }
    }
}

fn short_config(style: &str) -> PpoConfig {
    let extra = if style == "sde" {
        "use_sde = true\nsde_sample_freq = 16\nlog_std_init = -1.0\ncritic_activation = \"tanh\"\n"
    } else {
        ""
    };
    let style = if style == "sde" { "minibatch" } else { style };
    let text = format!(
        r#"{extra}style = "{style}"
total_steps = 2048
n_envs = 4
n_steps = 128
batch_size = 64
n_epochs = 2
train_pi_iters = 5
train_v_iters = 5
hidden = [32, 32]
layer_m = 2
gamma = 0.99
gae_lambda = 0.95
clip = 0.2
pi_lr = 0.001
v_lr = 0.001
ent_coef = 0.01
max_grad_norm = 0.5
target_kl = 0.02
normalize_obs = "running"
"#
    );
    toml::from_str(&text).unwrap()
}

fn run_with_threads(env: &str, style: &str, threads: usize, seed: u64) -> (Vec<String>, String) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut t = Trainer::new(env, &short_config(style), seed).unwrap();
        let mut rows = Vec::new();
        while !t.done() {
            let m = t.update().unwrap();
            rows.push(format!(
                "{} {} {} {} {} {} {} {}",
                m.steps, m.mean_return, m.pi_loss, m.v_loss, m.approx_kl, m.entropy, m.clip_frac, m.pi_steps
            ));
        }
        (rows, serde_json::to_string(&t.policy()).unwrap())
    })
}

#[test]
fn same_seed_gives_identical_metrics_and_weights_for_one_and_two_threads() {
    // pendulum-sde: gSDE noise and a tanh critic
    for (env, style) in [("acrobot", "minibatch"), ("pendulum", "spinup"), ("pendulum", "sde")] {
        let one = run_with_threads(env, style, 1, 7);
        let two = run_with_threads(env, style, 2, 7);
        assert_eq!(one.0, two.0, "{env}: metrics differ");
        assert_eq!(one.1, two.1, "{env}: weights differ");
        // and the seed matters: the equality above is not vacuous
        assert_ne!(run_with_threads(env, style, 2, 8).1, one.1, "{env}: another seed gave the same weights");
    }
}

/// The default CartPole config trains both policies to the reward threshold (seed 0).
#[test]
fn cartpole_defaults_reach_the_threshold_for_original_and_modified_policies() {
    let mut cfg = magnets::config::RunConfig::load("cartpole", None).unwrap();
    for layer_m in [0, 2] {
        cfg.ppo.layer_m = layer_m;
        let mut t = Trainer::new("cartpole", &cfg.ppo, 0).unwrap();
        while !t.done() {
            t.update().unwrap();
        }
        let r = magnets::policy::evaluate(&t.policy(), "CartPole-v1", 100, 1000).unwrap();
        assert!(r.mean >= 475.0, "Layer-M {layer_m}: 100-episode mean {}", r.mean);
    }
}

/// A checkpoint restores networks, statistics, counters, RNG and both Adam states, with either
/// learning engine.
#[test]
fn checkpoints_restore_the_whole_training_state() {
    for engine in [magnets::ppo::Engine::Native, magnets::ppo::Engine::Burn] {
        let mut cfg = short_config("minibatch");
        cfg.engine = engine;
        let mut t = Trainer::new("acrobot", &cfg, 4).unwrap();
        t.update().unwrap();
        t.update().unwrap();
        let c = t.checkpoint();
        let dir = std::env::temp_dir().join(format!("magnets-ckpt-{}-{engine:?}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("checkpoint.json");
        c.save(&path).unwrap();
        let loaded = magnets::ppo::checkpoint::Checkpoint::load(&path).unwrap();
        let mut r1 = Trainer::resume(loaded.clone(), None).unwrap();
        let c1 = r1.checkpoint();
        assert_eq!(c1.actor, c.actor);
        assert_eq!(c1.critic, c.critic);
        assert_eq!(c1.log_std, c.log_std);
        assert_eq!(c1.norm, c.norm);
        assert_eq!((c1.steps, c1.updates, c1.episodes), (c.steps, c.updates, c.episodes));
        assert_eq!(serde_json::to_string(&c1.rng).unwrap(), serde_json::to_string(&c.rng).unwrap());
        assert_eq!(r1.policy(), t.policy());
        // resuming is deterministic ...
        let mut r2 = Trainer::resume(loaded.clone(), None).unwrap();
        let (m1, m2) = (r1.update().unwrap(), r2.update().unwrap());
        assert_eq!((m1.update, m1.steps), (3, c.steps + 512));
        assert_eq!(
            format!("{:?}", (m1.pi_loss, m1.v_loss, m1.approx_kl)),
            format!("{:?}", (m2.pi_loss, m2.v_loss, m2.approx_kl))
        );
        assert_eq!(r1.policy(), r2.policy());
        // ... and the saved Adam moments are what it continues with: fresh ones step differently
        let mut reset = loaded;
        reset.learner = match reset.learner {
            LearnerState::Burn { actor_ids, log_std_id, critic_ids, .. } => {
                let fresh = burn::optim::AdamConfig::new().init().into_bytes().unwrap().to_vec();
                LearnerState::Burn { actor_ids, log_std_id, critic_ids, pi_opt: fresh.clone(), v_opt: fresh }
            }
            LearnerState::Native { pi_adam, v_adam } => {
                let fresh = |a: &magnets::ppo::native::Adam| {
                    magnets::ppo::native::Adam::new(a.moment_1.iter().map(|m| m.len()), a.epsilon)
                };
                LearnerState::Native { pi_adam: fresh(&pi_adam), v_adam: fresh(&v_adam) }
            }
        };
        let mut r3 = Trainer::resume(reset, None).unwrap();
        r3.update().unwrap();
        assert_ne!(r3.policy(), r1.policy(), "{engine:?}: the optimizer state made no difference");
        std::fs::write(&path, "{}").unwrap();
        assert!(magnets::ppo::checkpoint::Checkpoint::load(&path)
            .unwrap_err()
            .to_string()
            .contains("not a valid checkpoint"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

/// The checkpoint of every native env's default config survives its JSON file: statistics that
/// are infinite in memory (the `bounds` normalizer's count) included.
#[test]
fn checkpoints_of_every_default_config_round_trip() {
    let dir = std::env::temp_dir().join(format!("magnets-ckpt-assets-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for entry in magnets::envs::registered().iter().filter(|e| !e.is_bridged()) {
        let cfg = magnets::config::RunConfig::load(entry.alias, None).unwrap();
        let t = Trainer::new(entry.id, &cfg.ppo, 3).unwrap();
        let c = t.checkpoint();
        let path = dir.join(format!("{}.json", entry.alias));
        c.save(&path).unwrap();
        let loaded = magnets::ppo::checkpoint::Checkpoint::load(&path)
            .unwrap_or_else(|e| panic!("{}: the checkpoint does not load back: {e}", entry.alias));
        assert_eq!(loaded.norm, c.norm, "{}", entry.alias);
        assert_eq!(loaded.ret_norm, c.ret_norm, "{}", entry.alias);
        let r = Trainer::resume(loaded, None).unwrap();
        assert_eq!(r.policy(), t.policy(), "{}", entry.alias);
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Train through the train stage into a fresh directory; returns the run and its directory.
fn train_stage(cfg: PpoConfig, seed: u64, tag: &str) -> (magnets::stages::train::TrainedRun, std::path::PathBuf) {
    train_stage_from(cfg, seed, tag, magnets::stages::train::Start::Fresh)
}

fn train_stage_from(
    cfg: PpoConfig,
    seed: u64,
    tag: &str,
    start: magnets::stages::train::Start,
) -> (magnets::stages::train::TrainedRun, std::path::PathBuf) {
    use magnets::stages::train::{run, TrainOptions};
    let dir = std::env::temp_dir().join(format!("magnets-restart-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut rc = magnets::config::RunConfig::load("cartpole", None).unwrap();
    rc.ppo = cfg;
    let opts = TrainOptions { env: "cartpole", cfg: &rc, seed, dir: &dir, start, steps: None, periodic: None };
    (run(&opts, &magnets::progress::Silent).unwrap(), dir)
}

#[test]
fn a_run_that_fails_its_restart_check_continues_as_a_fresh_run_from_the_next_seed() {
    let mut cfg = short_config("minibatch");
    cfg.restart_at = 1024;
    cfg.restarts = 1;
    cfg.select_episodes = 2;
    // a bar no CartPole policy reaches: attempt 0 fails its check at 1024 steps
    cfg.restart_below = 1e9;
    let (restarted, dir) = train_stage(cfg.clone(), 5, "fail");
    assert_eq!(restarted.attempt, 1);
    // the reference: a plain trainer from the next attempt's seed, no restart rule
    let mut plain_cfg = cfg.clone();
    plain_cfg.restart_at = 0;
    let mut t = Trainer::new("cartpole", &plain_cfg, magnets::seeds::restart_seed(5)).unwrap();
    let mut steps = Vec::new();
    while !t.done() {
        steps.push(t.update().unwrap().steps);
    }
    assert_eq!(serde_json::to_string(&restarted.policy.net).unwrap(), serde_json::to_string(&t.policy().net).unwrap());
    // metrics.csv holds the kept attempt's rows only, from its first update
    let csv = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let rows: Vec<u64> = csv.lines().skip(1).map(|l| l.split(',').nth(1).unwrap().parse().unwrap()).collect();
    assert_eq!(rows, steps);
    // and the checkpoint says which attempt it is, so a resume does not restart it again
    let c = magnets::ppo::checkpoint::Checkpoint::load(&dir.join("checkpoint.json")).unwrap();
    assert_eq!(c.attempt, 1);
    let _ = std::fs::remove_dir_all(&dir);

    // a bar every policy clears: no restart, the run is the seed's own
    cfg.restart_below = -1e9;
    let (kept, dir) = train_stage(cfg.clone(), 5, "pass");
    assert_eq!(kept.attempt, 0);
    let mut t = Trainer::new("cartpole", &plain_cfg, 5).unwrap();
    while !t.done() {
        t.update().unwrap();
    }
    let plain_net = serde_json::to_string(&t.policy().net).unwrap();
    assert_eq!(serde_json::to_string(&kept.policy.net).unwrap(), plain_net);
    let _ = std::fs::remove_dir_all(&dir);

    // a run that ends before its check (`train --steps` below restart_at) is never checked: no
    // error, no restart, the seed's own run
    cfg.restart_below = 1e9;
    cfg.restart_at = cfg.total_steps + 1;
    assert_eq!(cfg.validate(), Ok(()));
    let (short, dir) = train_stage(cfg, 5, "short");
    assert_eq!(short.attempt, 0);
    assert_eq!(serde_json::to_string(&short.policy.net).unwrap(), plain_net);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A modified policy whose Layer-M fires on no state (here built so: zero weights, bias −1)
/// gets no gradient into its body and stays dead; the train stage gives such an attempt up after
/// `DEAD_LAYER_M_UPDATES` updates and goes on from the next seed, as a fresh run from that seed
/// trains. With the check off the same start keeps its dead Layer-M to the end.
#[test]
fn a_dead_layer_m_restarts_the_attempt_from_the_next_seed() {
    use magnets::nn::{Dense, ReluNet};
    use magnets::policy::PolicyNet;
    use magnets::stages::train::Start;
    let mut cfg = short_config("minibatch");
    cfg.normalize_obs = magnets::ppo::ObsNormalization::None;
    // 4 envs x 128 steps an update: the check has its 5 updates in a row by 2560 steps
    cfg.total_steps = 5120;
    assert_eq!(magnets::ppo::config::DEAD_LAYER_M_UPDATES, 5);
    let PolicyNet::Relu(net) = Trainer::new("cartpole", &cfg, 9).unwrap().policy().net else { unreachable!() };
    let mut layers = net.layers().to_vec();
    let k = layers.len() - 2;
    let dead =
        Dense::new(vec![vec![0.0; layers[k].in_dim()]; layers[k].out_dim()], vec![-1.0; layers[k].out_dim()], true);
    layers[k] = dead.unwrap();
    let dead_actor = ReluNet::new(layers).unwrap();
    let share = |net: &PolicyNet, states: &[[f32; 4]]| {
        let PolicyNet::Relu(n) = net else { unreachable!() };
        let (body, _) = n.split_last().unwrap();
        states.iter().filter(|s| body.eval(&s[..]).iter().any(|&h| h > 0.0)).count() as f64 / states.len() as f64
    };
    // CartPole states from its reset box and beyond it
    let states: Vec<[f32; 4]> = (0..200)
        .map(|i| {
            let t = i as f32 / 199.0 - 0.5;
            [0.5 * t, -1.3 * t, 0.2 * t.sin(), 2.0 * t.cos() - 1.0]
        })
        .collect();

    let (restarted, dir) = train_stage_from(cfg.clone(), 9, "dead", Start::Warm(dead_actor.clone()));
    assert_eq!((restarted.attempt, restarted.dead_restarts), (1, 1));
    // the reference: a plain trainer from the next attempt's seed
    let mut t = Trainer::new("cartpole", &cfg, magnets::seeds::restart_seed(9)).unwrap();
    while !t.done() {
        t.update().unwrap();
    }
    assert_eq!(serde_json::to_string(&restarted.policy.net).unwrap(), serde_json::to_string(&t.policy().net).unwrap());
    assert!(share(&restarted.policy.net, &states) > 0.2, "the kept attempt's Layer-M fires");
    let c = magnets::ppo::checkpoint::Checkpoint::load(&dir.join("checkpoint.json")).unwrap();
    assert_eq!((c.attempt, c.dead_restarts), (1, 1));
    let _ = std::fs::remove_dir_all(&dir);

    // the check off: the dead Layer-M is trained to the end and is still dead there
    cfg.dead_layer_m_below = 0.0;
    let (kept, dir) = train_stage_from(cfg, 9, "dead-off", Start::Warm(dead_actor));
    assert_eq!((kept.attempt, kept.dead_restarts), (0, 0));
    assert_eq!(share(&kept.policy.net, &states), 0.0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `kl_check = "epoch"` checks the KL stop over the whole rollout after each pass over it
/// (OmniSafe's check), so every update makes at least one whole pass: 4 envs x 128 steps in
/// minibatches of 64 are 8 policy steps a pass. With a target no step can stay under, the
/// minibatch check ends each update after its first step (the first minibatch's KL is 0); the
/// epoch check after exactly one pass; with a target no update reaches, both make all 4 passes.
#[test]
fn the_epoch_kl_check_makes_at_least_one_whole_pass_per_update() {
    use magnets::ppo::KlCheck::{Epoch, Minibatch};
    let pi_steps = |kl_check, target_kl| -> Vec<usize> {
        let mut cfg = short_config("minibatch");
        (cfg.n_epochs, cfg.target_kl, cfg.kl_check) = (4, target_kl, kl_check);
        let mut t = Trainer::new("cartpole", &cfg, 7).unwrap();
        let mut steps = Vec::new();
        while !t.done() {
            steps.push(t.update().unwrap().pi_steps);
        }
        steps
    };
    assert_eq!(pi_steps(Minibatch, 1e-12), [1; 4]);
    assert_eq!(pi_steps(Epoch, 1e-12), [8; 4]);
    assert_eq!(pi_steps(Minibatch, 1e9), [32; 4]);
    assert_eq!(pi_steps(Epoch, 1e9), [32; 4]);
    let mut spinup = short_config("spinup");
    spinup.kl_check = Epoch;
    let e = Trainer::new("cartpole", &spinup, 0).err().expect("refused").to_string();
    assert!(e.contains("ppo.kl_check"), "{e}");
}
