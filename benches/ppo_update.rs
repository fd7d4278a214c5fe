//! One PPO update (a rollout, then the learning epochs) with each env's default settings, and
//! the learning alone on a fixed rollout: where training time goes.
//!
//! cargo bench --bench ppo_update

use criterion::{criterion_group, criterion_main, Criterion};
use magnets::config::RunConfig;
use magnets::ppo::Trainer;

fn update(c: &mut Criterion) {
    let mut g = c.benchmark_group("ppo_update");
    g.sample_size(10);
    for alias in ["cartpole", "acrobot", "lunarlander", "mountaincar-continuous"] {
        let cfg = RunConfig::load(alias, None).unwrap();
        let mut t = Trainer::new(alias, &cfg.ppo, 0).unwrap();
        // a few updates first, so that the statistics are those of a run under way
        for _ in 0..3 {
            t.update().unwrap();
        }
        g.bench_function(alias, |b| b.iter(|| t.update().unwrap()));
    }
    g.finish();
}

/// One minibatch step of each engine alone (no rollout): a CartPole-sized actor and critic
/// (4 -> 64 -> 64 -> 2, batch 256) and a LunarLander-sized one (8 -> 64 -> 64 -> 4, batch 64).
fn minibatch(c: &mut Criterion) {
    use magnets::ppo::burn_learner::BurnLearner;
    use magnets::ppo::init::{actor_ir, critic_ir};
    use magnets::ppo::learner::{Learner, MiniBatch, PiSettings};
    use magnets::ppo::native::{ActorHead, Hidden, NativeActor, NativeCritic, NativeLearner};
    use rand::RngExt;
    let mut g = c.benchmark_group("ppo_minibatch");
    for (name, od, outputs, rows) in [("cartpole_256", 4, 2, 256), ("lunarlander_64", 8, 4, 64)] {
        let mut rng = magnets::seeds::stream(0, 9);
        let actor = actor_ir(od, &[64, 64], 0, outputs, &mut rng);
        let critic = critic_ir(od, &[64, 64], false, &mut rng);
        let mut u = |lo: f32, hi: f32| lo + (hi - lo) * rng.random::<f32>();
        let b = MiniBatch {
            rows,
            obs: (0..rows * od).map(|_| u(-1.0, 1.0)).collect(),
            actions: (0..rows).map(|_| (u(0.0, outputs as f32) as usize).min(outputs - 1) as f32).collect(),
            old_logp: (0..rows).map(|_| (1.0 / outputs as f32).ln()).collect(),
            adv: (0..rows).map(|_| u(-1.0, 1.0)).collect(),
            returns: (0..rows).map(|_| u(-1.0, 1.0)).collect(),
            cost_returns: Vec::new(),
        };
        let s = PiSettings { lr: 1e-4, clip: 0.2, ent_coef: 0.0, kl_stop: None, max_grad_norm: 0.5, joint_clip: None };
        let mut native = NativeLearner::new(
            NativeActor::new(&actor, ActorHead::Categorical, vec![], None),
            NativeCritic::new(&critic, Hidden::Relu, None),
        );
        let mut burn = BurnLearner::new(&actor, None, &critic, false, Some(outputs), false, None).unwrap();
        g.bench_function(format!("native/{name}"), |bench| bench.iter(|| native.pi_v_step(&b, &s, 1e-4)));
        g.bench_function(format!("burn/{name}"), |bench| bench.iter(|| burn.pi_v_step(&b, &s, 1e-4)));
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = minibatch, update
}
criterion_main!(benches);
