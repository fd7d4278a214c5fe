//! `Magnets`: one tiny ReLU network per live Layer-M neuron, feeding the modified policy's head.

use super::{Dense, NnError, ReluNet, Workspace};
use serde::{Deserialize, Serialize};

/// A MAGNets policy network: `head(net_1(s), …, net_M(s))`. Each net maps the state to one value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "MagnetsJson", into = "MagnetsJson")]
pub struct Magnets {
    nets: Vec<ReluNet>,
    head: Dense,
}

#[derive(Serialize, Deserialize)]
struct MagnetsJson {
    nets: Vec<ReluNet>,
    head: Dense,
}

impl Magnets {
    /// MAGNets from their nets (all with the same input size, one output each) and a head
    /// with one input per net.
    pub fn new(nets: Vec<ReluNet>, head: Dense) -> Result<Self, NnError> {
        let first = nets.first().ok_or_else(|| NnError::Shape("MAGNets need at least one net".into()))?;
        let in_dim = first.in_dim();
        for (k, n) in nets.iter().enumerate() {
            if n.in_dim() != in_dim {
                return Err(NnError::Shape(format!("MAGNet {k} reads {} inputs, MAGNet 0 reads {in_dim}", n.in_dim())));
            }
            if n.out_dim() != 1 {
                return Err(NnError::Shape(format!("MAGNet {k} has {} outputs; a MAGNet has one", n.out_dim())));
            }
        }
        if head.in_dim() != nets.len() {
            return Err(NnError::Shape(format!("head reads {} inputs for {} MAGNets", head.in_dim(), nets.len())));
        }
        Ok(Magnets { nets, head })
    }

    /// The per-neuron nets.
    pub fn nets(&self) -> &[ReluNet] {
        &self.nets
    }
    /// The action head.
    pub fn head(&self) -> &Dense {
        &self.head
    }
    /// State dimension.
    pub fn in_dim(&self) -> usize {
        self.nets[0].in_dim()
    }
    /// Number of action outputs.
    pub fn out_dim(&self) -> usize {
        self.head.out_dim()
    }
    /// Number of parameters.
    pub fn num_params(&self) -> usize {
        self.nets.iter().map(ReluNet::num_params).sum::<usize>() + self.head.num_params()
    }
    /// A workspace big enough for every net and the head.
    pub fn workspace(&self) -> Workspace {
        let mut ws = Workspace::with_width(self.nets.iter().map(ReluNet::max_width).max().expect("non-empty"));
        ws.h = vec![0.0; self.nets.len()];
        ws
    }

    /// The Layer-M values `net_i(s)` into `h`.
    pub fn activations(&self, x: &[f32], ws: &mut Workspace, h: &mut [f32]) {
        for (hi, net) in h.iter_mut().zip(&self.nets) {
            net.forward(x, ws, std::slice::from_mut(hi));
        }
    }

    /// Evaluate on `x` into `out`; allocation-free with `self.workspace()`.
    pub fn forward(&self, x: &[f32], ws: &mut Workspace, out: &mut [f32]) {
        let mut h = std::mem::take(&mut ws.h);
        h.resize(self.nets.len(), 0.0);
        self.activations(x, ws, &mut h);
        self.head.forward(&h, out);
        ws.h = h;
    }

    /// Evaluate on `x`, allocating.
    pub fn eval(&self, x: &[f32]) -> Vec<f32> {
        let mut out = vec![0.0; self.out_dim()];
        self.forward(x, &mut self.workspace(), &mut out);
        out
    }

    /// One equivalent `ReluNet`: the nets side by side (first layers stacked, later layers
    /// block-diagonal), then the head. A net shallower than the deepest is extended with
    /// identity ReLU layers, which is exact because its output already passed a ReLU.
    pub fn flatten(&self) -> Result<ReluNet, NnError> {
        let depth = self.nets.iter().map(|n| n.layers().len()).max().expect("non-empty");
        for (k, n) in self.nets.iter().enumerate() {
            if n.layers().len() < depth && !n.layers().last().expect("non-empty").relu {
                return Err(NnError::Shape(format!(
                    "MAGNet {k} is shallower than the others and ends without ReLU; cannot align it"
                )));
            }
        }
        let identity = Dense::new(vec![vec![1.0]], vec![0.0], true).expect("1x1 layer");
        let layer_of =
            |n: &ReluNet, l: usize| -> Dense { n.layers().get(l).cloned().unwrap_or_else(|| identity.clone()) };
        let mut layers = Vec::with_capacity(depth + 1);
        for l in 0..depth {
            let blocks: Vec<Dense> = self.nets.iter().map(|n| layer_of(n, l)).collect();
            let relu = blocks[0].relu;
            if blocks.iter().any(|b| b.relu != relu) {
                return Err(NnError::Shape(format!("MAGNets disagree on ReLU at layer {l}; cannot stack them")));
            }
            let width_in: usize = if l == 0 { self.in_dim() } else { blocks.iter().map(Dense::in_dim).sum() };
            let mut rows = Vec::new();
            let mut bias = Vec::new();
            let mut offset = 0;
            for b in &blocks {
                for (o, r) in b.rows().into_iter().enumerate() {
                    let row = if l == 0 {
                        r
                    } else {
                        let mut full = vec![0.0; width_in];
                        full[offset..offset + r.len()].copy_from_slice(&r);
                        full
                    };
                    rows.push(row);
                    bias.push(b.bias(o));
                }
                offset += b.in_dim();
            }
            layers.push(Dense::new(rows, bias, relu)?);
        }
        layers.push(self.head.clone());
        ReluNet::new(layers)
    }
}

impl TryFrom<MagnetsJson> for Magnets {
    type Error = NnError;
    fn try_from(j: MagnetsJson) -> Result<Self, NnError> {
        Magnets::new(j.nets, j.head)
    }
}

impl From<Magnets> for MagnetsJson {
    fn from(m: Magnets) -> Self {
        MagnetsJson { nets: m.nets, head: m.head }
    }
}
