//! A policy as straight-line code, independent of the target language: named units, each
//! `relu?(bias + Σ coef · input)`, grouped into commented blocks (one per MAGNet, or one per
//! layer of a plain network), then the output units and the action rule. The Python, C and
//! Rust writers walk this one structure, so the three programs compute the same thing.
//!
//! Every sum runs bias first, then the inputs in order — the order of `Dense::forward` — so a
//! float32 program reproduces the IR bit for bit. Terms with a zero weight are left out, and
//! so are units that are zero everywhere or feed nothing (exact simplifications).

use crate::envs::Space;
use crate::nn::{Dense, ReluNet};
use crate::policy::{PolicyFile, PolicyNet};

/// One computed value.
#[derive(Clone, Debug, PartialEq)]
pub struct Unit {
    pub name: String,
    pub bias: f32,
    /// `(coefficient, name of an input or earlier unit)`, in input order; no zero coefficients.
    pub terms: Vec<(f32, String)>,
    pub relu: bool,
}

/// Units that belong together (one MAGNet, or one layer), with a comment that says what they are.
#[derive(Clone, Debug, PartialEq)]
pub struct Block {
    pub comment: String,
    pub units: Vec<Unit>,
}

/// How the outputs become an action.
#[derive(Clone, Debug, PartialEq)]
pub enum ActionRule {
    /// The index of the largest output, the first on ties.
    Argmax,
    /// The outputs (means) clipped to `[low, high]` per dimension.
    Clip { low: Vec<f32>, high: Vec<f32> },
}

/// A policy as straight-line code.
#[derive(Clone, Debug, PartialEq)]
pub struct Program {
    /// One line saying what the policy is (env, kind, size), for the file headers.
    pub title: String,
    /// Extra header lines (dead neurons removed, rounding).
    pub notes: Vec<String>,
    /// Names of the state components, in order.
    pub inputs: Vec<String>,
    pub blocks: Vec<Block>,
    /// The output units (logits or means), named `out0`, `out1`, ...
    pub outputs: Vec<Unit>,
    pub action: ActionRule,
}

impl Program {
    /// Names of the inputs that some unit reads (unused state components need no variable).
    pub fn used_inputs(&self) -> Vec<(usize, &str)> {
        let reads = |name: &str| {
            self.blocks
                .iter()
                .flat_map(|b| &b.units)
                .chain(&self.outputs)
                .any(|u| u.terms.iter().any(|(_, n)| n == name))
        };
        self.inputs.iter().enumerate().filter(|(_, n)| reads(n)).map(|(i, n)| (i, n.as_str())).collect()
    }

    /// Number of multiplications in one decision.
    pub fn num_multiplies(&self) -> usize {
        self.blocks.iter().flat_map(|b| &b.units).chain(&self.outputs).map(|u| u.terms.len()).sum()
    }
}

/// Units of one dense layer reading `inputs`, named by `name(o)`.
fn layer_units(layer: &Dense, inputs: &[String], name: impl Fn(usize) -> String) -> Vec<Unit> {
    (0..layer.out_dim())
        .map(|o| Unit {
            name: name(o),
            bias: layer.bias(o),
            terms: inputs
                .iter()
                .enumerate()
                .filter(|(i, _)| layer.weight(o, *i) != 0.0)
                .map(|(i, n)| (layer.weight(o, i), n.clone()))
                .collect(),
            relu: layer.relu,
        })
        .collect()
}

/// Remove exact dead weight: ReLU units with no terms and a bias ≤ 0 are zero everywhere, so
/// they and the terms that read them go; then units nothing reads go (last block first).
fn prune(blocks: &mut [Block], outputs: &mut [Unit]) {
    loop {
        let zero: Vec<String> = blocks
            .iter()
            .flat_map(|b| &b.units)
            .filter(|u| u.relu && u.terms.is_empty() && u.bias <= 0.0)
            .map(|u| u.name.clone())
            .collect();
        if zero.is_empty() {
            break;
        }
        for b in blocks.iter_mut() {
            b.units.retain(|u| !zero.contains(&u.name));
            for u in &mut b.units {
                u.terms.retain(|(_, n)| !zero.contains(n));
            }
        }
        for u in outputs.iter_mut() {
            u.terms.retain(|(_, n)| !zero.contains(n));
        }
    }
    let mut read: std::collections::HashSet<String> =
        outputs.iter().flat_map(|u| u.terms.iter().map(|(_, n)| n.clone())).collect();
    for b in blocks.iter_mut().rev() {
        for u in b.units.iter().rev() {
            if read.contains(&u.name) {
                read.extend(u.terms.iter().map(|(_, n)| n.clone()));
            }
        }
        b.units.retain(|u| read.contains(&u.name));
    }
}

fn action_rule(space: &Space) -> ActionRule {
    match space {
        Space::Discrete(_) => ActionRule::Argmax,
        Space::Box(b) => ActionRule::Clip { low: b.low.clone(), high: b.high.clone() },
    }
}

/// The program of a policy file; `names` are the state components (one per input).
pub fn from_policy(policy: &PolicyFile, names: &[String]) -> Program {
    assert_eq!(names.len(), policy.in_dim(), "one name per input");
    let action = action_rule(&policy.action_space);
    let kind = format!("{:?}", policy.kind).to_lowercase();
    match &policy.net {
        PolicyNet::Magnets(m) => {
            let live = policy.live_neurons.clone().unwrap_or_else(|| (0..m.nets().len()).collect());
            let mut blocks = Vec::new();
            let mut m_names = Vec::new();
            for (k, net) in m.nets().iter().enumerate() {
                let id = k + 1;
                let mut units = Vec::new();
                let mut inputs = names.to_vec();
                let depth = net.layers().len();
                for (l, layer) in net.layers().iter().enumerate() {
                    let last = l + 1 == depth;
                    let us = layer_units(layer, &inputs, |o| {
                        if last {
                            format!("m{id}")
                        } else {
                            format!("m{id}_h{}_{}", l + 1, o + 1)
                        }
                    });
                    inputs = us.iter().map(|u| u.name.clone()).collect();
                    units.extend(us);
                }
                m_names.push(format!("m{id}"));
                let hidden: Vec<String> = net.layers()[..depth - 1].iter().map(|d| d.out_dim().to_string()).collect();
                let shape = if hidden.is_empty() { "linear".to_string() } else { hidden.join("x") + " ReLU" };
                blocks.push(Block {
                    comment: format!(
                        "MAGNet {id}: imitates Layer-M neuron {} ({shape})",
                        live.get(k).copied().unwrap_or(k)
                    ),
                    units,
                });
            }
            let outputs = layer_units(m.head(), &m_names, |o| format!("out{o}"));
            let mut notes = Vec::new();
            if let Some(lm) = policy.layer_m {
                let dead: Vec<String> = (0..lm).filter(|j| !live.contains(j)).map(|j| j.to_string()).collect();
                if !dead.is_empty() {
                    notes.push(format!("dead Layer-M neurons removed (never active on the data): {}", dead.join(", ")));
                }
            }
            let mut p = Program {
                title: format!(
                    "{} {kind} policy: {} MAGNets of Layer-M {}, {} parameters",
                    policy.env,
                    m.nets().len(),
                    policy.layer_m.unwrap_or(m.nets().len()),
                    policy.num_params()
                ),
                notes,
                inputs: names.to_vec(),
                blocks,
                outputs,
                action,
            };
            prune(&mut p.blocks, &mut p.outputs);
            p
        }
        PolicyNet::Relu(net) => {
            let mut p = from_net(net, names, action);
            p.title = format!("{} {kind} policy: {}", policy.env, p.title);
            p
        }
        PolicyNet::Tree(_) => panic!("a decision tree is written by export::tree_src, not as straight-line code"),
    }
}

/// The program of a plain network: one block per hidden layer.
pub fn from_net(net: &ReluNet, names: &[String], action: ActionRule) -> Program {
    assert_eq!(names.len(), net.in_dim(), "one name per input");
    let mut inputs = names.to_vec();
    let mut blocks = Vec::new();
    let depth = net.layers().len();
    for (l, layer) in net.layers()[..depth - 1].iter().enumerate() {
        let units = layer_units(layer, &inputs, |o| format!("h{}_{}", l + 1, o + 1));
        inputs = units.iter().map(|u| u.name.clone()).collect();
        let act = if layer.relu { "ReLU" } else { "linear" };
        blocks.push(Block { comment: format!("layer {}: {} {act} units", l + 1, layer.out_dim()), units });
    }
    let outputs = layer_units(&net.layers()[depth - 1], &inputs, |o| format!("out{o}"));
    let sizes: Vec<String> = net.layers().iter().map(|d| d.out_dim().to_string()).collect();
    let mut p = Program {
        title: format!("network {} -> {}, {} parameters", net.in_dim(), sizes.join(" -> "), net.num_params()),
        notes: Vec::new(),
        inputs: names.to_vec(),
        blocks,
        outputs,
        action,
    };
    prune(&mut p.blocks, &mut p.outputs);
    p
}

/// `policy` with every weight and bias rounded to `decimals` decimal places.
pub fn round_policy(policy: &PolicyFile, decimals: u32) -> PolicyFile {
    let scale = 10f64.powi(decimals as i32);
    let r = |v: f32| ((v as f64 * scale).round() / scale) as f32;
    let round_dense = |d: &Dense| -> Dense {
        let rows = d.rows().into_iter().map(|row| row.into_iter().map(r).collect()).collect();
        Dense::new(rows, d.biases().iter().map(|b| r(*b)).collect(), d.relu).expect("same shape")
    };
    let round_net = |n: &ReluNet| ReluNet::new(n.layers().iter().map(round_dense).collect()).expect("same shape");
    let net = match &policy.net {
        PolicyNet::Relu(n) => PolicyNet::Relu(round_net(n)),
        PolicyNet::Magnets(m) => PolicyNet::Magnets(
            crate::nn::Magnets::new(m.nets().iter().map(round_net).collect(), round_dense(m.head()))
                .expect("same shape"),
        ),
        PolicyNet::Tree(t) => PolicyNet::Tree(round_tree(t, &r)),
    };
    PolicyFile { net, ..policy.clone() }
}

/// A tree with its thresholds and coefficients rounded by `r` (an axis guard's 1 stays 1).
fn round_tree(t: &crate::nn::DecisionTree, r: &dyn Fn(f32) -> f32) -> crate::nn::DecisionTree {
    use crate::nn::{Guard, Leaf, Node};
    let terms = |v: &[(usize, f32)]| v.iter().map(|(i, c)| (*i, r(*c))).collect::<Vec<_>>();
    let nodes = t
        .nodes()
        .iter()
        .map(|n| match n {
            Node::Split { guard, then, otherwise } => Node::Split {
                guard: Guard { terms: terms(&guard.terms), threshold: r(guard.threshold) },
                then: *then,
                otherwise: *otherwise,
            },
            Node::Leaf(Leaf::Affine { bias, terms: t }) => Node::Leaf(Leaf::Affine {
                bias: bias.iter().map(|b| r(*b)).collect(),
                terms: t.iter().map(|v| terms(v)).collect(),
            }),
            Node::Leaf(Leaf::Action(a)) => Node::Leaf(Leaf::Action(*a)),
        })
        .collect();
    crate::nn::DecisionTree::new(t.in_dim(), t.out_dim(), nodes).expect("rounding keeps the shape")
}

/// A number as a literal every target reads back to the same `f32`: the shortest decimal
/// that round-trips, with a decimal point or exponent (`1.0`, `0.25`, `1e-7`).
pub fn literal(v: f32) -> String {
    let s = format!("{v:?}");
    if s.contains(['.', 'e', 'E']) || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        s + ".0"
    }
}

/// `bias + c1 * x1 - c2 * x2 ...` with `lit` formatting the magnitudes (negation is exact, so
/// `a - c * x` equals `a + (-c) * x`).
pub fn sum_expression(u: &Unit, lit: &dyn Fn(f32) -> String) -> String {
    let mut s = String::new();
    let has_bias = u.bias != 0.0 || u.terms.is_empty();
    if has_bias {
        s.push_str(&lit(u.bias));
    }
    for (k, (c, n)) in u.terms.iter().enumerate() {
        let first = k == 0 && !has_bias;
        match (first, c.is_sign_negative()) {
            (true, false) => s.push_str(&format!("{} * {n}", lit(*c))),
            (true, true) => s.push_str(&format!("-{} * {n}", lit(-c))),
            (false, false) => s.push_str(&format!(" + {} * {n}", lit(*c))),
            (false, true) => s.push_str(&format!(" - {} * {n}", lit(-c))),
        }
    }
    s
}
