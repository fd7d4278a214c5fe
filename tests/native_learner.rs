//! The native learning engine against burn's autodiff: on random networks and minibatches, the
//! policy loss (categorical, diagonal Gaussian, gSDE; with Layer-M or without) and the value loss
//! (ReLU and tanh critics) and every parameter's gradient agree within float tolerance; and a
//! step of each engine moves the networks alike.

use burn::module::Param;
use burn::optim::GradientsParams;
use burn::tensor::{Device, Tensor, TensorData};
use magnets::nn::ReluNet;
use magnets::ppo::burn_learner::BurnLearner;
use magnets::ppo::init::{actor_ir, critic_ir};
use magnets::ppo::learner::{Learner, MiniBatch, PiSettings};
use magnets::ppo::loss::{categorical_logp, clipped_surrogate, gaussian_logp, sde_logp, value_loss};
use magnets::ppo::model::{to_vec, Actor, Mlp};
use magnets::ppo::native::{ActorHead, Hidden, NativeActor, NativeCritic, NativeLearner};
use magnets::seeds::{stream, Rng};
use rand::RngExt;

/// A random minibatch of `rows` observations, actions of the head's kind and log-probabilities
/// near (not at) the networks', so that some ratios clip.
fn batch(rows: usize, od: usize, head: ActorHead, outputs: usize, rng: &mut Rng) -> MiniBatch {
    let mut u = |lo: f32, hi: f32| lo + (hi - lo) * rng.random::<f32>();
    let obs = (0..rows * od).map(|_| u(-2.0, 2.0)).collect();
    let actions = match head {
        ActorHead::Categorical => {
            (0..rows).map(|_| (u(0.0, outputs as f32) as usize).min(outputs - 1) as f32).collect()
        }
        _ => (0..rows * outputs).map(|_| u(-1.5, 1.5)).collect(),
    };
    MiniBatch {
        rows,
        obs,
        actions,
        old_logp: (0..rows).map(|_| u(-3.0, 0.0)).collect(),
        adv: (0..rows).map(|_| u(-2.0, 2.0)).collect(),
        returns: (0..rows).map(|_| u(-5.0, 5.0)).collect(),
        cost_returns: Vec::new(),
    }
}

fn settings() -> PiSettings {
    PiSettings { lr: 1e-3, clip: 0.2, ent_coef: 0.01, kl_stop: None, max_grad_norm: 0.5, joint_clip: None }
}

/// burn's loss and gradients of the actor `net` (+ log-std) on `b`, flattened as the native
/// engine flattens them.
fn burn_actor_gradients(net: &ReluNet, log_std: &[f32], head: ActorHead, b: &MiniBatch) -> (f64, Vec<f32>) {
    let d = Device::flex().autodiff();
    let n = b.rows;
    let ls = (!log_std.is_empty())
        .then(|| Param::from_tensor(Tensor::<1>::from_data(TensorData::new(log_std.to_vec(), [log_std.len()]), &d)));
    let actor = Actor { mlp: Mlp::from_ir(net, &d), log_std: ls };
    let od = b.obs.len() / n;
    let obs = Tensor::<2>::from_data(TensorData::new(b.obs.clone(), [n, od]), &d);
    let out_dim = net.out_dim();
    let t1 = |v: &[f32]| Tensor::<1>::from_data(TensorData::new(v.to_vec(), [n]), &d);
    let (logp, entropy) = match head {
        ActorHead::Categorical => {
            let mut one_hot = vec![0.0f32; n * out_dim];
            for (j, a) in b.actions.iter().enumerate() {
                one_hot[j * out_dim + *a as usize] = 1.0;
            }
            let oh = Tensor::<2>::from_data(TensorData::new(one_hot, [n, out_dim]), &d);
            categorical_logp(actor.mlp.forward(obs), oh)
        }
        ActorHead::Gaussian => {
            let acts = Tensor::<2>::from_data(TensorData::new(b.actions.clone(), [n, out_dim]), &d);
            gaussian_logp(actor.mlp.forward(obs), actor.log_std.as_ref().unwrap().val(), acts)
        }
        ActorHead::StateDependent => {
            let acts = Tensor::<2>::from_data(TensorData::new(b.actions.clone(), [n, out_dim]), &d);
            let (latent, means) = actor.mlp.forward_latent(obs, actor.mlp.layers.len() - 1);
            sde_logp(means, latent, actor.log_std.as_ref().unwrap().val(), acts)
        }
    };
    let (surrogate, _, _) = clipped_surrogate(logp, t1(&b.old_logp), t1(&b.adv), 0.2);
    let loss = surrogate - entropy.mul_scalar(0.01f32);
    let value = to_vec(loss.clone().detach())[0] as f64;
    let grads = GradientsParams::from_grads(loss.backward(), &actor);
    let mut flat = Vec::new();
    for l in &actor.mlp.layers {
        flat.extend(to_vec(grads.get::<2>(l.weight.id).expect("a weight gradient")));
        flat.extend(to_vec(grads.get::<1>(l.bias.as_ref().unwrap().id).expect("a bias gradient")));
    }
    if let Some(p) = &actor.log_std {
        flat.extend(to_vec(grads.get::<1>(p.id).expect("a log-std gradient")));
    }
    (value, flat)
}

fn assert_close(what: &str, ours: &[f32], theirs: &[f32]) {
    assert_eq!(ours.len(), theirs.len(), "{what}: gradient lengths");
    let scale = theirs.iter().fold(0.0f32, |m, v| m.max(v.abs())).max(1e-6);
    let worst = ours.iter().zip(theirs).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
    assert!(worst <= 2e-4 * scale, "{what}: largest difference {worst} (largest gradient {scale})");
    assert!(scale > 1e-4, "{what}: the gradients are all but zero, the comparison says nothing");
}

#[test]
fn actor_gradients_equal_burns() {
    let mut rng = stream(11, 0);
    let cases = [
        (ActorHead::Categorical, 4, vec![16, 16], 0, 2, 64),
        (ActorHead::Categorical, 8, vec![32, 16], 3, 4, 33),
        (ActorHead::Gaussian, 3, vec![16, 8], 0, 1, 40),
        (ActorHead::Gaussian, 6, vec![16, 16], 2, 3, 17),
        (ActorHead::StateDependent, 2, vec![16, 16], 0, 1, 50),
        (ActorHead::StateDependent, 5, vec![12, 8], 3, 2, 31),
    ];
    for (k, (head, od, hidden, layer_m, outputs, rows)) in cases.into_iter().enumerate() {
        let net = actor_ir(od, &hidden, layer_m, outputs, &mut rng);
        let latent = net.layers().last().unwrap().in_dim();
        let log_std: Vec<f32> = match head {
            ActorHead::Categorical => vec![],
            ActorHead::Gaussian => (0..outputs).map(|d| -0.5 + 0.3 * d as f32).collect(),
            ActorHead::StateDependent => (0..latent * outputs).map(|j| -1.0 + 0.05 * j as f32).collect(),
        };
        let b = batch(rows, od, head, outputs, &mut rng);
        let mut native = NativeActor::new(&net, head, log_std.clone(), None);
        let (pi, ours) = native.gradients(&b, &settings());
        let (loss, theirs) = burn_actor_gradients(&net, &log_std, head, &b);
        assert!((pi.loss - loss).abs() <= 1e-4 * (1.0 + loss.abs()), "case {k}: loss {} vs burn {loss}", pi.loss);
        assert_close(&format!("case {k} ({head:?})"), &ours, &theirs);
    }
}

#[test]
fn critic_gradients_equal_burns() {
    let mut rng = stream(12, 0);
    for (k, tanh) in [false, true, false].into_iter().enumerate() {
        let net = critic_ir(5, &[16, 16], tanh, &mut rng);
        let b = batch(40 + k, 5, ActorHead::Gaussian, 1, &mut rng);
        let hidden = if tanh { Hidden::Tanh } else { Hidden::Relu };
        let (loss, ours) = NativeCritic::new(&net, hidden, None).gradients(&b);
        let d = Device::flex().autodiff();
        let mut mlp = Mlp::from_ir(&net, &d);
        mlp.tanh = tanh;
        let obs = Tensor::<2>::from_data(TensorData::new(b.obs.clone(), [b.rows, 5]), &d);
        let ret = Tensor::<1>::from_data(TensorData::new(b.returns.clone(), [b.rows]), &d);
        let l = value_loss(mlp.forward(obs), ret);
        let value = to_vec(l.clone().detach())[0] as f64;
        let grads = GradientsParams::from_grads(l.backward(), &mlp);
        let mut theirs = Vec::new();
        for layer in &mlp.layers {
            theirs.extend(to_vec(grads.get::<2>(layer.weight.id).unwrap()));
            theirs.extend(to_vec(grads.get::<1>(layer.bias.as_ref().unwrap().id).unwrap()));
        }
        assert!((loss - value).abs() <= 1e-4 * (1.0 + value.abs()), "tanh {tanh}: {loss} vs {value}");
        assert_close(&format!("critic (tanh {tanh})"), &ours, &theirs);
    }
}

/// Several policy and value steps of both engines from the same networks and minibatches: the
/// networks stay together (within float drift), the steps are taken alike (KL stop included).
#[test]
fn steps_of_both_engines_move_the_networks_alike() {
    let mut rng = stream(13, 0);
    let (od, outputs) = (4, 2);
    let actor = actor_ir(od, &[16, 16], 2, outputs, &mut rng);
    let critic = critic_ir(od, &[16, 16], false, &mut rng);
    let mut burn = BurnLearner::new(&actor, None, &critic, false, Some(outputs), false, None).unwrap();
    let mut native = NativeLearner::new(
        NativeActor::new(&actor, ActorHead::Categorical, vec![], None),
        NativeCritic::new(&critic, Hidden::Relu, None),
    );
    let s = settings();
    for step in 0..6 {
        let b = batch(64, od, ActorHead::Categorical, outputs, &mut rng);
        let (pb, vb) = burn.pi_v_step(&b, &s, 1e-3);
        let (pn, vn) = native.pi_v_step(&b, &s, 1e-3);
        assert_eq!(pb.stepped, pn.stepped, "step {step}");
        assert!((pb.approx_kl - pn.approx_kl).abs() < 1e-4, "step {step}: kl {} vs {}", pb.approx_kl, pn.approx_kl);
        assert!((vb - vn).abs() <= 1e-4 * (1.0 + vb.abs()), "step {step}: value loss {vb} vs {vn}");
    }
    // past the KL early stop neither steps
    let b = batch(64, od, ActorHead::Categorical, outputs, &mut rng);
    let stop = PiSettings { kl_stop: Some(1e-9), ..settings() };
    assert!(!burn.pi_v_step(&b, &stop, 1e-3).0.stepped && !native.pi_v_step(&b, &stop, 1e-3).0.stepped);
    for (a, b) in [(burn.actor_ir(), native.actor_ir()), (burn.critic_ir(), native.critic_ir())] {
        for (la, lb) in a.layers().iter().zip(b.layers()) {
            for (x, y) in la.input_major().iter().zip(lb.input_major()).chain(la.biases().iter().zip(lb.biases())) {
                assert!((x - y).abs() <= 1e-4, "after 6 steps: {x} vs {y}");
            }
        }
    }
}

/// SB3's joint clip: with `vf_coef` 1 and a norm that never binds it is exactly the separate
/// steps; with a tight norm it differs from clipping each network on its own, because the
/// critic's gradient then shrinks the actor's step.
#[test]
fn the_joint_clip_is_the_separate_steps_until_the_norm_binds() {
    let mut rng = stream(14, 0);
    let (od, outputs) = (4, 2);
    let actor = actor_ir(od, &[16, 16], 0, outputs, &mut rng);
    let critic = critic_ir(od, &[16, 16], false, &mut rng);
    let learner = || {
        NativeLearner::new(
            NativeActor::new(&actor, ActorHead::Categorical, vec![], None),
            NativeCritic::new(&critic, Hidden::Relu, None),
        )
    };
    let batches: Vec<MiniBatch> = (0..5).map(|_| batch(64, od, ActorHead::Categorical, outputs, &mut rng)).collect();
    let run = |s: PiSettings| {
        let mut l = learner();
        for b in &batches {
            l.pi_v_step(b, &s, 1e-3);
        }
        (l.actor_ir(), l.critic_ir())
    };
    let loose = PiSettings { max_grad_norm: 1e9, ..settings() };
    assert_eq!(run(loose), run(PiSettings { joint_clip: Some(1.0), ..loose }));
    let tight = PiSettings { max_grad_norm: 0.05, ..settings() };
    assert_ne!(run(tight).0, run(PiSettings { joint_clip: Some(0.5), ..tight }).0);
}
