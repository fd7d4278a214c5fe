//! Fitting MAGNets in burn: one MAGNet (state -> k -> k -> 1, ReLU throughout) per live Layer-M
//! neuron, trained by MSE regression on the neuron's activations, then converted to the IR.

use super::config::MagnetsConfig;
use super::dataset::{split_modified, Dataset, DatasetError};
use crate::envs::Space;
use crate::nn::{Dense, Magnets, ReluNet};
use crate::policy::{argmax, PolicyFile};
use crate::ppo::model::{to_vec, Mlp};
use crate::seeds::{self, Rng};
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
    /// Discrete actions: the share of validation states where the MAGNets policy picks the
    /// modified policy's action (`None` for continuous actions).
    pub agreement: Option<f64>,
    /// Continuous actions: the mean |difference| between the MAGNets policy's and the modified
    /// policy's action means on validation states (`None` for discrete actions).
    pub mean_abs_error: Option<f64>,
    pub train_rows: usize,
    pub val_rows: usize,
    /// Of those rows, the states DAgger added (the MAGNets policy's own episodes).
    pub dagger_rows: usize,
    /// With DAgger: the selection score of each fit (the first, then one per round).
    pub dagger_selection: Vec<crate::policy::Score>,
    /// With DAgger: which of those fits this is (the best).
    pub dagger_kept: Option<usize>,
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

/// The training data of the live neurons: states standardized with the training split's
/// statistics (folded into the MAGNets' first layers afterwards) and the neurons' activations.
struct Targets {
    /// Per state dimension: mean and standard deviation over the training split.
    mean: Vec<f64>,
    std: Vec<f64>,
    /// `[n × state_dim]`, standardized.
    states: Vec<f32>,
    /// `[n × live]`: the live neurons' activations.
    values: Vec<f32>,
    live: usize,
}

impl Targets {
    fn new(ds: &Dataset, live: &[usize], train: &[usize]) -> Self {
        let (sd, m, n) = (ds.state_dim, ds.layer_m, ds.len());
        let mean: Vec<f64> = (0..sd)
            .map(|d| train.iter().map(|&k| ds.states[k * sd + d] as f64).sum::<f64>() / train.len() as f64)
            .collect();
        let std: Vec<f64> = (0..sd)
            .map(|d| {
                let v = train.iter().map(|&k| (ds.states[k * sd + d] as f64 - mean[d]).powi(2)).sum::<f64>()
                    / train.len() as f64;
                v.sqrt().max(1e-6)
            })
            .collect();
        let states =
            ds.states.iter().enumerate().map(|(j, v)| ((*v as f64 - mean[j % sd]) / std[j % sd]) as f32).collect();
        let values =
            (0..n).flat_map(|k| live.iter().map(move |&i| (k, i))).map(|(k, i)| ds.activations[k * m + i]).collect();
        Targets { mean, std, states, values, live: live.len() }
    }

    /// Mean activation of live neuron `j` over `rows`.
    fn mean_of(&self, j: usize, rows: &[usize]) -> f64 {
        rows.iter().map(|&r| self.values[r * self.live + j] as f64).sum::<f64>() / rows.len() as f64
    }
}

/// Distil the modified `policy` on `ds` into MAGNets of size `cfg.magnet_size`.
/// `on_epoch(epoch, train_loss)` reports progress.
pub fn fit_magnets(
    policy: &PolicyFile,
    ds: &Dataset,
    cfg: &MagnetsConfig,
    seed: u64,
    on_epoch: impl FnMut(usize, f64),
) -> Result<Distilled, DistillError> {
    cfg.validate().map_err(DistillError::Config)?;
    let (_, head) = split_modified(policy)?;
    let n = ds.len();
    if n < 10 {
        return Err(DistillError::TooSmall(n));
    }
    let dead = ds.dead_neurons();
    let live: Vec<usize> = (0..ds.layer_m).filter(|i| !dead.contains(i)).collect();
    if live.is_empty() {
        return Err(DistillError::AllDead);
    }
    let mut rng = seeds::stream(seed, seeds::DISTILL);
    let mut idx: Vec<usize> = (0..n).collect();
    idx.shuffle(&mut rng);
    let n_val = ((n as f64) * cfg.val_fraction).round() as usize;
    let (train_idx, val_idx) = idx.split_at(n - n_val);
    let mut train_idx = train_idx.to_vec();
    let targets = Targets::new(ds, &live, &train_idx);
    let group = train(&targets, ds.state_dim, cfg, &mut train_idx, &mut rng, on_epoch);
    let magnets = to_magnets(&group, &targets, &head, &live);
    let fits = live
        .iter()
        .enumerate()
        .map(|(j, &neuron)| neuron_fit(&magnets, ds, &targets, j, neuron, &train_idx, val_idx))
        .collect();
    let check = if val_idx.is_empty() { &train_idx[..] } else { val_idx };
    let score = action_score(&magnets, ds, check, &policy.action_space);
    let discrete = matches!(policy.action_space, Space::Discrete(_));
    Ok(Distilled {
        magnets,
        live,
        dead,
        fits,
        agreement: discrete.then_some(score),
        mean_abs_error: (!discrete).then_some(score),
        train_rows: train_idx.len(),
        val_rows: val_idx.len(),
        dagger_rows: 0,
        dagger_selection: Vec::new(),
        dagger_kept: None,
    })
}

/// Train one MAGNet per live neuron together (they share no parameters, so the sum of their
/// MSEs trains each exactly as it would be trained alone).
fn train(
    targets: &Targets,
    sd: usize,
    cfg: &MagnetsConfig,
    train_idx: &mut [usize],
    rng: &mut Rng,
    mut on_epoch: impl FnMut(usize, f64),
) -> MagnetGroup {
    let device = Device::flex().autodiff();
    let (k, nl) = (cfg.magnet_size, targets.live);
    let nets = (0..nl)
        .map(|j| {
            let mut net = Mlp::new(&[sd, k, k, 1], 1.0, rng, &device);
            // start the output unit at the neuron's mean activation, i.e. alive
            let mu = targets.mean_of(j, train_idx);
            let b = Tensor::<1>::from_data(TensorData::new(vec![mu as f32], [1]), &device);
            net.layers[2].bias = Some(Param::from_tensor(b));
            net
        })
        .collect();
    let mut group = MagnetGroup { nets };
    let mut opt = AdamConfig::new().init();
    for epoch in 0..cfg.epochs {
        train_idx.shuffle(rng);
        let (mut total, mut seen) = (0.0, 0usize);
        for chunk in train_idx.chunks(cfg.batch_size) {
            let b = chunk.len();
            let x = Tensor::<2>::from_data(TensorData::new(rows(&targets.states, sd, chunk), [b, sd]), &device);
            let y = Tensor::<2>::from_data(TensorData::new(rows(&targets.values, nl, chunk), [b, nl]), &device);
            let preds: Vec<Tensor<2>> = group.nets.iter().map(|net| relu(net.forward(x.clone()))).collect();
            let loss = (Tensor::cat(preds, 1) - y).powi_scalar(2).mean_dim(0).sum();
            total += to_vec(loss.clone().detach())[0] as f64 * b as f64;
            seen += b;
            let grads = GradientsParams::from_grads(loss.backward(), &group);
            group = opt.step(cfg.lr, group, grads);
        }
        on_epoch(epoch, total / seen as f64 / nl as f64);
    }
    group
}

/// The trained MAGNets in the IR (standardization folded in, final ReLU) with the modified
/// policy's head restricted to the live neurons.
fn to_magnets(group: &MagnetGroup, targets: &Targets, head: &Dense, live: &[usize]) -> Magnets {
    let nets: Vec<ReluNet> = group
        .nets
        .iter()
        .map(|net| {
            let ir = net.to_ir(Some((&targets.mean, &targets.std)));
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
    Magnets::new(nets, live_head).expect("consistent MAGNets")
}

/// MSE (and R²) of MAGNet `j` against its neuron on `set`, measured on the IR (what is saved).
fn mse_r2(magnets: &Magnets, ds: &Dataset, targets: &Targets, j: usize, set: &[usize]) -> (f64, f64) {
    let sd = ds.state_dim;
    let mut ws = magnets.workspace();
    let ys: Vec<f64> = set.iter().map(|&r| targets.values[r * targets.live + j] as f64).collect();
    let mse = set
        .iter()
        .zip(&ys)
        .map(|(&r, y)| {
            let mut o = [0.0f32];
            magnets.nets()[j].forward(&ds.states[r * sd..(r + 1) * sd], &mut ws, &mut o);
            (o[0] as f64 - y).powi(2)
        })
        .sum::<f64>()
        / set.len().max(1) as f64;
    let my = ys.iter().sum::<f64>() / ys.len().max(1) as f64;
    let var = ys.iter().map(|y| (y - my).powi(2)).sum::<f64>() / ys.len().max(1) as f64;
    (mse, if var > 0.0 { 1.0 - mse / var } else { f64::NAN })
}

fn neuron_fit(
    magnets: &Magnets,
    ds: &Dataset,
    targets: &Targets,
    j: usize,
    neuron: usize,
    train: &[usize],
    val: &[usize],
) -> NeuronFit {
    let (train_mse, _) = mse_r2(magnets, ds, targets, j, train);
    let (val_mse, val_r2) = if val.is_empty() { (f64::NAN, f64::NAN) } else { mse_r2(magnets, ds, targets, j, val) };
    NeuronFit { neuron, train_mse, val_mse, val_r2 }
}

/// Discrete: the share of `rows` where the MAGNets policy's argmax is the modified policy's;
/// continuous: the mean |difference| of the action means there.
fn action_score(magnets: &Magnets, ds: &Dataset, rows: &[usize], space: &Space) -> f64 {
    let sd = ds.state_dim;
    let mut ws = magnets.workspace();
    let mut h = vec![0.0f32; magnets.nets().len()];
    let mut out = vec![0.0f32; magnets.out_dim()];
    let mut total = 0.0;
    for &r in rows {
        magnets.activations(&ds.states[r * sd..(r + 1) * sd], &mut ws, &mut h);
        magnets.head().forward(&h, &mut out);
        let want = &ds.action_outputs[r * ds.outputs..(r + 1) * ds.outputs];
        total += match space {
            Space::Discrete(_) => (argmax(&out) == argmax(want)) as u8 as f64,
            Space::Box(_) => out.iter().zip(want).map(|(a, b)| (a - b).abs() as f64).sum::<f64>() / out.len() as f64,
        };
    }
    total / rows.len() as f64
}
