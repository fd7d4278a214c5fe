//! Distillation in burn: one MAGNet (state -> k -> k -> 1, ReLU throughout) per live Layer-M
//! neuron, trained by MSE regression on the neuron's activations, then converted to the IR.

use super::config::MagnetsConfig;
use super::dataset::{split_modified, Dataset, DatasetError};
use crate::envs::Space;
use crate::nn::{Dense, Magnets, ReluNet};
use crate::policy::{argmax, PolicyFile};
use crate::ppo::model::{to_vec, Mlp};
use crate::seeds;
use burn::module::{Module, Param};
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor, TensorData};
use rand::seq::SliceRandom;
use serde::Serialize;

/// How well one MAGNet reproduces its neuron.
#[derive(Clone, Debug, Serialize)]
pub struct NeuronFit {
    /// Index of the Layer-M neuron.
    pub neuron: usize,
    pub train_mse: f64,
    pub val_mse: f64,
    /// 1 - MSE / variance of the neuron on the validation states.
    pub val_r2: f64,
}

/// The outcome of distillation.
#[derive(Clone, Debug)]
pub struct Distilled {
    pub magnets: Magnets,
    /// Layer-M neurons that got a MAGNet, in MAGNet order.
    pub live: Vec<usize>,
    pub dead: Vec<usize>,
    pub fits: Vec<NeuronFit>,
    /// Share of validation states where the MAGNets policy picks the modified policy's action
    /// (discrete), or mean |difference| of the means (continuous).
    pub agreement: f64,
    pub train_rows: usize,
    pub val_rows: usize,
}

#[derive(Module, Debug)]
struct MagnetGroup {
    nets: Vec<Mlp>,
}

/// What can go wrong in distillation.
#[derive(Debug, thiserror::Error)]
pub enum DistillError {
    #[error(transparent)]
    Dataset(#[from] DatasetError),
    #[error("config: {0}")]
    Config(String),
    #[error("every Layer-M neuron is zero on every collected state: the modified policy's actions do not depend on the state, so there is nothing to distil")]
    AllDead,
    #[error("the dataset has {0} rows; distillation needs at least 10")]
    TooSmall(usize),
}

fn rows(data: &[f32], width: usize, idx: &[usize]) -> Vec<f32> {
    let mut v = Vec::with_capacity(idx.len() * width);
    for &k in idx {
        v.extend_from_slice(&data[k * width..(k + 1) * width]);
    }
    v
}

/// Distil the modified `policy` on `ds` into MAGNets of size `cfg.magnet_size`.
/// `on_epoch(epoch, train_loss)` reports progress.
pub fn distill(
    policy: &PolicyFile,
    ds: &Dataset,
    cfg: &MagnetsConfig,
    seed: u64,
    mut on_epoch: impl FnMut(usize, f64),
) -> Result<Distilled, DistillError> {
    cfg.validate().map_err(DistillError::Config)?;
    let (_, head) = split_modified(policy)?;
    let n = ds.len();
    if n < 10 {
        return Err(DistillError::TooSmall(n));
    }
    let (sd, m) = (ds.state_dim, ds.layer_m);
    let dead = ds.dead_neurons();
    let live: Vec<usize> = (0..m).filter(|i| !dead.contains(i)).collect();
    if live.is_empty() {
        return Err(DistillError::AllDead);
    }
    let mut rng = seeds::stream(seed, seeds::DISTILL);
    let mut idx: Vec<usize> = (0..n).collect();
    idx.shuffle(&mut rng);
    let n_val = ((n as f64) * cfg.val_fraction).round() as usize;
    let (train_idx, val_idx) = idx.split_at(n - n_val);
    let mut train_idx = train_idx.to_vec();

    // Inputs are standardized for training; the statistics are folded into the first layers.
    let mean: Vec<f64> = (0..sd)
        .map(|d| train_idx.iter().map(|&k| ds.states[k * sd + d] as f64).sum::<f64>() / train_idx.len() as f64)
        .collect();
    let std: Vec<f64> = (0..sd)
        .map(|d| {
            let v = train_idx.iter().map(|&k| (ds.states[k * sd + d] as f64 - mean[d]).powi(2)).sum::<f64>()
                / train_idx.len() as f64;
            v.sqrt().max(1e-6)
        })
        .collect();
    let norm_states: Vec<f32> =
        ds.states.iter().enumerate().map(|(j, v)| ((*v as f64 - mean[j % sd]) / std[j % sd]) as f32).collect();
    let targets: Vec<f32> =
        (0..n).flat_map(|k| live.iter().map(move |&i| (k, i))).map(|(k, i)| ds.activations[k * m + i]).collect();
    let nl = live.len();

    let device = Device::flex().autodiff();
    let k = cfg.magnet_size;
    let nets = (0..nl)
        .map(|j| {
            let mut net = Mlp::new(&[sd, k, k, 1], 1.0, &mut rng, &device);
            // start the output unit at the neuron's mean activation, i.e. alive
            let mu = train_idx.iter().map(|&r| targets[r * nl + j] as f64).sum::<f64>() / train_idx.len() as f64;
            let b = Tensor::<1>::from_data(TensorData::new(vec![mu as f32], [1]), &device);
            net.layers[2].bias = Some(Param::from_tensor(b));
            net
        })
        .collect();
    let mut group = MagnetGroup { nets };
    let mut opt = AdamConfig::new().init();
    for epoch in 0..cfg.epochs {
        train_idx.shuffle(&mut rng);
        let (mut total, mut seen) = (0.0, 0usize);
        for chunk in train_idx.chunks(cfg.batch_size) {
            let b = chunk.len();
            let x = Tensor::<2>::from_data(TensorData::new(rows(&norm_states, sd, chunk), [b, sd]), &device);
            let y = Tensor::<2>::from_data(TensorData::new(rows(&targets, nl, chunk), [b, nl]), &device);
            let preds: Vec<Tensor<2>> = group.nets.iter().map(|net| relu(net.forward(x.clone()))).collect();
            let pred = Tensor::cat(preds, 1);
            // sum over MAGNets of each one's MSE: the nets share no parameters, so this
            // trains each exactly as it would be trained alone
            let loss = (pred - y).powi_scalar(2).mean_dim(0).sum();
            total += to_vec(loss.clone().detach())[0] as f64 * b as f64;
            seen += b;
            let grads = GradientsParams::from_grads(loss.backward(), &group);
            group = opt.step(cfg.lr, group, grads);
        }
        on_epoch(epoch, total / seen as f64 / nl as f64);
    }

    let magnet_nets: Vec<ReluNet> = group
        .nets
        .iter()
        .map(|net| {
            let ir = net.to_ir(Some((&mean, &std)));
            let mut layers = ir.layers().to_vec();
            layers.last_mut().expect("three layers").relu = true;
            ReluNet::new(layers).expect("valid MAGNet")
        })
        .collect();
    let live_head = Dense::new(
        head.rows().iter().map(|r| live.iter().map(|&i| r[i]).collect()).collect(),
        head.biases().to_vec(),
        head.relu,
    )
    .expect("head restricted to live neurons");
    let magnets = Magnets::new(magnet_nets, live_head).expect("consistent MAGNets");

    // Fit and agreement, measured on the IR (what is saved), not on the burn model.
    let mut ws = magnets.workspace();
    let mut h = vec![0.0f32; nl];
    let mut out = vec![0.0f32; magnets.out_dim()];
    let fit = |set: &[usize], j: usize, h_of: &mut dyn FnMut(usize) -> f32| -> (f64, f64) {
        let ys: Vec<f64> = set.iter().map(|&r| targets[r * nl + j] as f64).collect();
        let mse =
            set.iter().zip(&ys).map(|(&r, y)| (h_of(r) as f64 - y).powi(2)).sum::<f64>() / set.len().max(1) as f64;
        let my = ys.iter().sum::<f64>() / ys.len().max(1) as f64;
        let var = ys.iter().map(|y| (y - my).powi(2)).sum::<f64>() / ys.len().max(1) as f64;
        (mse, if var > 0.0 { 1.0 - mse / var } else { f64::NAN })
    };
    let fits = live
        .iter()
        .enumerate()
        .map(|(j, &neuron)| {
            let mut h_of = |r: usize| {
                let mut o = [0.0f32];
                magnets.nets()[j].forward(&ds.states[r * sd..(r + 1) * sd], &mut ws, &mut o);
                o[0]
            };
            let (train_mse, _) = fit(&train_idx, j, &mut h_of);
            let (val_mse, val_r2) = if val_idx.is_empty() { (f64::NAN, f64::NAN) } else { fit(val_idx, j, &mut h_of) };
            NeuronFit { neuron, train_mse, val_mse, val_r2 }
        })
        .collect();
    let check = if val_idx.is_empty() { &train_idx[..] } else { val_idx };
    let mut agree = 0.0;
    for &r in check {
        magnets.activations(&ds.states[r * sd..(r + 1) * sd], &mut ws, &mut h);
        magnets.head().forward(&h, &mut out);
        let want = &ds.action_outputs[r * ds.outputs..(r + 1) * ds.outputs];
        agree += match policy.action_space {
            Space::Discrete(_) => (argmax(&out) == argmax(want)) as u8 as f64,
            Space::Box(_) => out.iter().zip(want).map(|(a, b)| (a - b).abs() as f64).sum::<f64>() / out.len() as f64,
        };
    }
    Ok(Distilled {
        magnets,
        live,
        dead,
        fits,
        agreement: agree / check.len() as f64,
        train_rows: train_idx.len(),
        val_rows: val_idx.len(),
    })
}
