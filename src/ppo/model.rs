//! The burn actor-critic: separate actor and critic MLPs (ReLU hidden layers), a categorical
//! head for discrete spaces and a diagonal Gaussian with state-independent log-std for boxes.
//! An optional Layer-M of M ReLU units sits right before the actor's head.

use super::init::{actor_ir, critic_ir, mlp_ir};
use crate::nn::{Dense, ReluNet};
use crate::seeds::Rng;
use burn::module::{Module, Param, ParamId};
use burn::nn::Linear;
use burn::tensor::activation::{relu, tanh};
use burn::tensor::{Device, Tensor, TensorData};

/// An MLP: ReLU (or tanh, with `tanh`) after every layer but the last.
#[derive(Module, Debug)]
pub struct Mlp {
    pub layers: Vec<Linear>,
    /// Hidden activation tanh instead of ReLU (the critic's option; an actor stays ReLU, as
    /// verification and the exported programs need).
    #[module(skip)]
    pub tanh: bool,
}

fn linear_from_rows(w: &[Vec<f32>], b: &[f32], device: &Device) -> Linear {
    let (out_dim, in_dim) = (w.len(), w[0].len());
    // burn stores weights input-major: [in, out]
    let mut data = vec![0.0f32; in_dim * out_dim];
    for (o, row) in w.iter().enumerate() {
        for (i, v) in row.iter().enumerate() {
            data[i * out_dim + o] = *v;
        }
    }
    let weight = Tensor::<2>::from_data(TensorData::new(data, [in_dim, out_dim]), device);
    let bias = Tensor::<1>::from_data(TensorData::new(b.to_vec(), [out_dim]), device);
    Linear { weight: Param::from_tensor(weight), bias: Some(Param::from_tensor(bias)) }
}

/// Values of a tensor as f32.
pub fn to_vec<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().convert::<f32>().try_to_vec::<f32>().expect("f32 tensor data")
}

impl Mlp {
    /// Sizes `[in, h1, ..., out]`; orthogonal init with gain sqrt(2) on hidden layers and
    /// `head_gain` on the last, zero biases (`init::mlp_ir`).
    pub fn new(sizes: &[usize], head_gain: f64, rng: &mut Rng, device: &Device) -> Self {
        Mlp::from_ir(&mlp_ir(sizes, head_gain, true, rng), device)
    }

    /// The same network from the IR (all hidden layers must be ReLU, the last linear).
    pub fn from_ir(net: &ReluNet, device: &Device) -> Self {
        Mlp {
            layers: net.layers().iter().map(|d| linear_from_rows(&d.rows(), d.biases(), device)).collect(),
            tanh: false,
        }
    }

    /// `from_ir` with given parameter ids (weight, bias per layer), so that a saved optimizer
    /// state finds its parameters again.
    pub fn from_ir_with_ids(net: &ReluNet, ids: &[u64], device: &Device) -> Self {
        let mut mlp = Mlp::from_ir(net, device);
        for (k, layer) in mlp.layers.iter_mut().enumerate() {
            layer.weight.id = ParamId::from(ids[2 * k]);
            if let Some(b) = &mut layer.bias {
                b.id = ParamId::from(ids[2 * k + 1]);
            }
        }
        mlp
    }

    /// Parameter ids, weight then bias per layer.
    pub fn param_ids(&self) -> Vec<u64> {
        self.layers.iter().flat_map(|l| [l.weight.id.val(), l.bias.as_ref().map_or(0, |b| b.id.val())]).collect()
    }

    /// Forward pass on a batch `[B, in]`.
    pub fn forward(&self, mut x: Tensor<2>) -> Tensor<2> {
        let n = self.layers.len();
        for (k, layer) in self.layers.iter().enumerate() {
            x = layer.forward(x);
            if k + 1 < n {
                x = if self.tanh { tanh(x) } else { relu(x) };
            }
        }
        x
    }

    /// Forward pass that also returns the output of the first `n_feat` layers (the latent
    /// features gSDE draws its noise from): `(latent [B, L], outputs [B, out])`.
    pub fn forward_latent(&self, mut x: Tensor<2>, n_feat: usize) -> (Tensor<2>, Tensor<2>) {
        let n = self.layers.len();
        let mut latent = None;
        for (k, layer) in self.layers.iter().enumerate() {
            x = layer.forward(x);
            if k + 1 < n {
                x = if self.tanh { tanh(x) } else { relu(x) };
            }
            if k + 1 == n_feat {
                latent = Some(x.clone());
            }
        }
        (latent.expect("n_feat is within the network"), x)
    }

    /// The network in the IR. With `norm = Some((mean, std))` the input normalization
    /// `(x - mean) / std` is folded into the first layer, so the IR reads raw states.
    pub fn to_ir(&self, norm: Option<(&[f64], &[f64])>) -> ReluNet {
        let n = self.layers.len();
        let layers = self
            .layers
            .iter()
            .enumerate()
            .map(|(k, l)| {
                let [in_dim, out_dim] = l.weight.val().dims();
                let wt = to_vec(l.weight.val());
                let b = l.bias.as_ref().map_or(vec![0.0; out_dim], |b| to_vec(b.val()));
                let mut rows: Vec<Vec<f64>> =
                    (0..out_dim).map(|o| (0..in_dim).map(|i| wt[i * out_dim + o] as f64).collect()).collect();
                let mut bias: Vec<f64> = b.iter().map(|v| *v as f64).collect();
                if let (0, Some((mean, std))) = (k, norm) {
                    for (row, bo) in rows.iter_mut().zip(bias.iter_mut()) {
                        for i in 0..in_dim {
                            row[i] /= std[i];
                            *bo -= row[i] * mean[i];
                        }
                    }
                }
                let rows32 = rows.iter().map(|r| r.iter().map(|v| *v as f32).collect()).collect();
                // a tanh network's hidden layers are stored linear; `forward_tanh` adds the tanh
                let relu = k + 1 < n && !self.tanh;
                Dense::new(rows32, bias.iter().map(|v| *v as f32).collect(), relu).expect("valid layer")
            })
            .collect();
        ReluNet::new(layers).expect("valid network")
    }
}

/// How a Gaussian actor explores.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GaussianNoise {
    /// A state-independent log-std per action dimension, starting at the value.
    Diagonal(f64),
    /// gSDE: a log-std per (unit of the head's input, action dimension), starting at the value.
    StateDependent(f64),
}

/// The policy network: an MLP to logits or means, and a log-std for Gaussian policies
/// (`[A]`, or `[L * A]` row-major for gSDE).
#[derive(Module, Debug)]
pub struct Actor {
    pub mlp: Mlp,
    pub log_std: Option<Param<Tensor<1>>>,
}

impl GaussianNoise {
    /// The initial log-std parameters for `outputs` action dimensions read from `latent`
    /// features: `[A]` diagonal, `[L × A]` state-dependent.
    pub fn initial_log_std(self, latent: usize, outputs: usize) -> Vec<f32> {
        match self {
            GaussianNoise::Diagonal(v) => vec![v as f32; outputs],
            GaussianNoise::StateDependent(v) => vec![v as f32; latent * outputs],
        }
    }
}

impl Actor {
    /// `obs -> hidden... -> [layer_m] -> outputs` (`init::actor_ir`); a Gaussian's log-std
    /// per action dimension, or per (head input, action dimension) for gSDE, whose features are
    /// the head's input (Layer-M when there is one, as SB3 takes the latent the action head
    /// reads; drawing the noise from the last hidden layer instead made the modified
    /// MountainCarContinuous policy fail on seeds 0-2).
    pub fn new(
        obs_dim: usize,
        hidden: &[usize],
        layer_m: usize,
        outputs: usize,
        gaussian: Option<GaussianNoise>,
        rng: &mut Rng,
        device: &Device,
    ) -> Self {
        let net = actor_ir(obs_dim, hidden, layer_m, outputs, rng);
        let latent = net.layers().last().expect("layers").in_dim();
        let log_std = gaussian.map(|noise| {
            let v = noise.initial_log_std(latent, outputs);
            let n = v.len();
            Param::from_tensor(Tensor::<1>::from_data(TensorData::new(v, [n]), device))
        });
        Actor { mlp: Mlp::from_ir(&net, device), log_std }
    }
}

/// The value network: an MLP to one output, ReLU or tanh hidden layers (`init::critic_ir`).
pub fn critic(obs_dim: usize, hidden: &[usize], tanh: bool, rng: &mut Rng, device: &Device) -> Mlp {
    let mut mlp = Mlp::from_ir(&critic_ir(obs_dim, hidden, tanh, rng), device);
    mlp.tanh = tanh;
    mlp
}

/// Plain-Rust inference of a critic in the IR (`Mlp::to_ir`; a tanh critic's hidden layers are
/// stored linear and the tanh is applied here); allocation-free.
pub struct CriticNet {
    net: ReluNet,
    tanh: bool,
    a: Vec<f32>,
    b: Vec<f32>,
}

impl CriticNet {
    pub fn new(net: ReluNet, tanh: bool) -> Self {
        let w = net.max_width();
        CriticNet { net, tanh, a: vec![0.0; w], b: vec![0.0; w] }
    }

    /// The value of `x` (one output).
    pub fn value(&mut self, x: &[f32]) -> f32 {
        let layers = self.net.layers();
        let n = layers.len();
        let mut out = [0.0f32];
        if n == 1 {
            layers[0].forward(x, &mut out);
            return out[0];
        }
        let tanh = self.tanh;
        let act = |y: &mut [f32]| {
            if tanh {
                y.iter_mut().for_each(|v| *v = v.tanh());
            }
        };
        let (mut cur, mut next) = (&mut self.a, &mut self.b);
        layers[0].forward(x, cur);
        act(&mut cur[..layers[0].out_dim()]);
        for layer in &layers[1..n - 1] {
            layer.forward(&cur[..layer.in_dim()], next);
            act(&mut next[..layer.out_dim()]);
            std::mem::swap(&mut cur, &mut next);
        }
        let last = &layers[n - 1];
        last.forward(&cur[..last.in_dim()], &mut out);
        out[0]
    }
}
