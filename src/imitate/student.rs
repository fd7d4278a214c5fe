//! The student: a modified-policy network (`obs -> hidden... -> Layer-M -> outputs`, ReLU,
//! `ppo::init::actor_ir`'s architecture and initialization) fitted in burn to a teacher's
//! actions — cross-entropy on the teacher's action for discrete spaces, squared error to its
//! clipped action for boxes. Inputs are standardized with the first data's statistics, folded
//! into the first layer of the network handed out, which reads raw states.

use crate::nn::ReluNet;
use crate::ppo::init::actor_ir;
use crate::ppo::model::{to_vec, Mlp};
use crate::seeds::Rng;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::activation::log_softmax;
use burn::tensor::{Device, Tensor, TensorData};
use rand::seq::SliceRandom;

/// States and the teacher's actions on them.
#[derive(Clone, Debug, Default)]
pub struct Labelled {
    pub state_dim: usize,
    /// `[n × state_dim]`, raw.
    pub states: Vec<f32>,
    /// Discrete: the teacher's action per state. Box: `[n × action_dim]` clipped actions.
    pub actions: Vec<f32>,
    pub action_dim: usize,
}

impl Labelled {
    /// Rows.
    pub fn len(&self) -> usize {
        self.states.len() / self.state_dim.max(1)
    }
    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }
}

/// The network being fitted, its optimizer and its input standardization.
pub struct Student {
    mlp: Mlp,
    opt: ModuleOptimizer,
    device: Device,
    mean: Vec<f64>,
    std: Vec<f64>,
    /// Discrete actions: the number of them; `None` for a box.
    discrete: Option<usize>,
}

fn standardization(data: &Labelled) -> (Vec<f64>, Vec<f64>) {
    let (sd, n) = (data.state_dim, data.len().max(1) as f64);
    let mean: Vec<f64> =
        (0..sd).map(|d| data.states.iter().skip(d).step_by(sd).map(|v| *v as f64).sum::<f64>() / n).collect();
    let std = (0..sd)
        .map(|d| {
            let var = data.states.iter().skip(d).step_by(sd).map(|v| (*v as f64 - mean[d]).powi(2)).sum::<f64>() / n;
            var.sqrt().max(1e-6)
        })
        .collect();
    (mean, std)
}

impl Student {
    /// A fresh student for `data`'s states (standardized by their statistics): `hidden` layers,
    /// Layer-M of `layer_m`, `outputs` outputs; `discrete` = the number of actions, if discrete.
    pub fn new(
        data: &Labelled,
        hidden: &[usize],
        layer_m: usize,
        outputs: usize,
        discrete: Option<usize>,
        rng: &mut Rng,
    ) -> Self {
        let device = Device::flex().autodiff();
        let ir = actor_ir(data.state_dim, hidden, layer_m, outputs, rng);
        let (mean, std) = standardization(data);
        Student { mlp: Mlp::from_ir(&ir, &device), opt: AdamConfig::new().init(), device, mean, std, discrete }
    }

    /// `epochs` passes of minibatch Adam over `data`; the mean loss of the last pass.
    pub fn fit(&mut self, data: &Labelled, epochs: usize, batch_size: usize, lr: f64, rng: &mut Rng) -> f64 {
        let (sd, ad) = (data.state_dim, data.action_dim);
        let x_all: Vec<f32> = data
            .states
            .iter()
            .enumerate()
            .map(|(j, v)| ((*v as f64 - self.mean[j % sd]) / self.std[j % sd]) as f32)
            .collect();
        let mut idx: Vec<usize> = (0..data.len()).collect();
        let mut last = f64::NAN;
        for _ in 0..epochs {
            idx.shuffle(rng);
            let (mut total, mut seen) = (0.0, 0usize);
            for chunk in idx.chunks(batch_size) {
                let b = chunk.len();
                let x: Vec<f32> = chunk.iter().flat_map(|&k| x_all[k * sd..(k + 1) * sd].iter().copied()).collect();
                let x = Tensor::<2>::from_data(TensorData::new(x, [b, sd]), &self.device);
                let out = self.mlp.forward(x);
                let loss = match self.discrete {
                    Some(n) => {
                        let mut one_hot = vec![0.0f32; b * n];
                        for (j, &k) in chunk.iter().enumerate() {
                            one_hot[j * n + data.actions[k] as usize] = 1.0;
                        }
                        let y = Tensor::<2>::from_data(TensorData::new(one_hot, [b, n]), &self.device);
                        (log_softmax(out, 1) * y).sum_dim(1).mean().neg()
                    }
                    None => {
                        let y: Vec<f32> =
                            chunk.iter().flat_map(|&k| data.actions[k * ad..(k + 1) * ad].iter().copied()).collect();
                        let y = Tensor::<2>::from_data(TensorData::new(y, [b, ad]), &self.device);
                        (out - y).powi_scalar(2).sum_dim(1).mean()
                    }
                };
                total += to_vec(loss.clone().detach())[0] as f64 * b as f64;
                seen += b;
                let grads = GradientsParams::from_grads(loss.backward(), &self.mlp);
                self.mlp = self.opt.step(lr, self.mlp.clone(), grads);
            }
            last = total / seen.max(1) as f64;
        }
        last
    }

    /// The network as it is now, reading raw states.
    pub fn net(&self) -> ReluNet {
        self.mlp.to_ir(Some((&self.mean, &self.std)))
    }
}
