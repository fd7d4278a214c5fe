//! `DecisionTree`: a binary tree of linear guards with action or affine leaves — the policy
//! form of the interpretable baselines. VIPER's CART trees are its axis-aligned case (each
//! guard reads one state component, each leaf names an action or holds constant means); PIRL's
//! programs are its oblique case (guards `w · x <= t`, affine leaves `b + K x`, the PD-like
//! controllers of its grammar). Inference is allocation-free and runs every sum in term order,
//! so the exported programs (which write the same sums) reproduce it bit for bit.

use super::NnError;
use serde::{Deserialize, Serialize};

/// `Σ coef · x[index] <= threshold`, summed in term order from zero.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Guard {
    /// `(state index, coefficient)`; one term with coefficient 1 is CART's `x[i] <= t`.
    pub terms: Vec<(usize, f32)>,
    pub threshold: f32,
}

impl Guard {
    /// CART's guard `x[index] <= threshold`.
    pub fn axis(index: usize, threshold: f32) -> Self {
        Guard { terms: vec![(index, 1.0)], threshold }
    }
    /// The guard's left-hand side at `x`.
    #[inline]
    pub fn value(&self, x: &[f32]) -> f32 {
        let mut s = 0.0f32;
        for (i, c) in &self.terms {
            s += c * x[*i];
        }
        s
    }
    /// Whether `x` takes the guard's `then` branch.
    #[inline]
    pub fn holds(&self, x: &[f32]) -> bool {
        self.value(x) <= self.threshold
    }
    /// The one state index of an axis-aligned guard (`x[i] <= t`), if it is one.
    pub fn axis_index(&self) -> Option<usize> {
        match self.terms[..] {
            [(i, c)] if c == 1.0 => Some(i),
            _ => None,
        }
    }
}

/// What a leaf outputs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Leaf {
    /// A discrete action (the tree's outputs are then its one-hot logits).
    Action(usize),
    /// Action means `bias[o] + Σ coef · x[index]` per output `o` (no terms: constants).
    Affine { bias: Vec<f32>, terms: Vec<Vec<(usize, f32)>> },
}

/// A node: a guard with its two subtrees, or a leaf.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Node {
    /// `then` is taken where the guard holds, `otherwise` elsewhere (node indices, both
    /// larger than this node's: the tree is stored parents first).
    Split {
        guard: Guard,
        then: usize,
        otherwise: usize,
    },
    Leaf(Leaf),
}

/// A decision tree over `in_dim` state components with `out_dim` outputs; node 0 is the root.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "TreeJson", into = "TreeJson")]
pub struct DecisionTree {
    in_dim: usize,
    out_dim: usize,
    nodes: Vec<Node>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TreeJson {
    in_dim: usize,
    out_dim: usize,
    nodes: Vec<Node>,
}

impl TryFrom<TreeJson> for DecisionTree {
    type Error = NnError;
    fn try_from(j: TreeJson) -> Result<Self, NnError> {
        DecisionTree::new(j.in_dim, j.out_dim, j.nodes)
    }
}
impl From<DecisionTree> for TreeJson {
    fn from(t: DecisionTree) -> Self {
        TreeJson { in_dim: t.in_dim, out_dim: t.out_dim, nodes: t.nodes }
    }
}

impl DecisionTree {
    /// A tree from its nodes (root first), checked: children after their parent and in range,
    /// every node reached once, indices within the state, actions and means within the outputs,
    /// every constant finite.
    pub fn new(in_dim: usize, out_dim: usize, nodes: Vec<Node>) -> Result<Self, NnError> {
        let bad = |m: String| Err(NnError::Shape(format!("decision tree: {m}")));
        if nodes.is_empty() || in_dim == 0 || out_dim == 0 {
            return bad("needs a node, an input and an output".into());
        }
        let mut parents = vec![0usize; nodes.len()];
        let terms_ok = |t: &[(usize, f32)]| t.iter().all(|(i, c)| *i < in_dim && c.is_finite());
        for (k, node) in nodes.iter().enumerate() {
            match node {
                Node::Split { guard, then, otherwise } => {
                    if *then <= k
                        || *otherwise <= k
                        || *then >= nodes.len()
                        || *otherwise >= nodes.len()
                        || then == otherwise
                    {
                        return bad(format!("node {k}: children {then}, {otherwise} must be distinct nodes after it"));
                    }
                    if guard.terms.is_empty() || !terms_ok(&guard.terms) || !guard.threshold.is_finite() {
                        return bad(format!("node {k}: a guard needs finite terms over inputs 0..{in_dim}"));
                    }
                    parents[*then] += 1;
                    parents[*otherwise] += 1;
                }
                Node::Leaf(Leaf::Action(a)) if *a >= out_dim => {
                    return bad(format!("node {k}: action {a} of {out_dim}"));
                }
                Node::Leaf(Leaf::Affine { bias, terms }) => {
                    if bias.len() != out_dim || terms.len() != out_dim {
                        return bad(format!("node {k}: an affine leaf needs {out_dim} biases and term lists"));
                    }
                    if !bias.iter().all(|b| b.is_finite()) || !terms.iter().all(|t| terms_ok(t)) {
                        return bad(format!("node {k}: affine leaf constants must be finite over inputs 0..{in_dim}"));
                    }
                }
                Node::Leaf(Leaf::Action(_)) => {}
            }
        }
        if let Some(k) = (1..nodes.len()).find(|k| parents[*k] != 1) {
            return bad(format!("node {k} has {} parents (every node but the root has one)", parents[k]));
        }
        Ok(DecisionTree { in_dim, out_dim, nodes })
    }

    pub fn in_dim(&self) -> usize {
        self.in_dim
    }
    pub fn out_dim(&self) -> usize {
        self.out_dim
    }
    /// The nodes, root first.
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }
    /// Number of nodes (guards and leaves).
    pub fn num_nodes(&self) -> usize {
        self.nodes.len()
    }
    /// Number of leaves.
    pub fn num_leaves(&self) -> usize {
        self.nodes.iter().filter(|n| matches!(n, Node::Leaf(_))).count()
    }
    /// Depth: guards on the longest root-to-leaf path.
    pub fn depth(&self) -> usize {
        let mut depth = vec![0usize; self.nodes.len()];
        for (k, n) in self.nodes.iter().enumerate() {
            if let Node::Split { then, otherwise, .. } = n {
                depth[*then] = depth[k] + 1;
                depth[*otherwise] = depth[k] + 1;
            }
        }
        depth.into_iter().max().unwrap_or(0)
    }
    /// Number of constants: guard coefficients and thresholds, leaf actions, biases and
    /// coefficients (an axis guard's coefficient 1 is not a constant: it is `x[i] <= t`).
    pub fn num_constants(&self) -> usize {
        self.nodes
            .iter()
            .map(|n| match n {
                Node::Split { guard, .. } => {
                    if guard.axis_index().is_some() {
                        1
                    } else {
                        guard.terms.len() + 1
                    }
                }
                Node::Leaf(Leaf::Action(_)) => 1,
                Node::Leaf(Leaf::Affine { bias, terms }) => bias.len() + terms.iter().map(Vec::len).sum::<usize>(),
            })
            .sum()
    }

    /// Index of the leaf node `x` reaches.
    #[inline]
    pub fn leaf_of(&self, x: &[f32]) -> usize {
        let mut k = 0;
        while let Node::Split { guard, then, otherwise } = &self.nodes[k] {
            k = if guard.holds(x) { *then } else { *otherwise };
        }
        k
    }

    /// The outputs at `x` into `out`: one-hot logits of an action leaf, or an affine leaf's
    /// means (bias first, then the terms in order). Allocation-free.
    #[inline]
    pub fn forward(&self, x: &[f32], out: &mut [f32]) {
        assert_eq!(x.len(), self.in_dim, "input length");
        assert_eq!(out.len(), self.out_dim, "output length");
        match &self.nodes[self.leaf_of(x)] {
            Node::Leaf(Leaf::Action(a)) => {
                out.fill(0.0);
                out[*a] = 1.0;
            }
            Node::Leaf(Leaf::Affine { bias, terms }) => {
                for ((o, b), t) in out.iter_mut().zip(bias).zip(terms) {
                    let mut s = *b;
                    for (i, c) in t {
                        s += c * x[*i];
                    }
                    *o = s;
                }
            }
            Node::Split { .. } => unreachable!("leaf_of ends at a leaf"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_leaf() -> DecisionTree {
        let nodes = vec![
            Node::Split { guard: Guard::axis(1, 0.5), then: 1, otherwise: 2 },
            Node::Leaf(Leaf::Action(0)),
            Node::Leaf(Leaf::Action(1)),
        ];
        DecisionTree::new(2, 2, nodes).unwrap()
    }

    #[test]
    fn guard_goes_then_at_and_below_the_threshold() {
        let t = two_leaf();
        let mut out = [0.0; 2];
        t.forward(&[9.0, 0.5], &mut out);
        assert_eq!(out, [1.0, 0.0]);
        t.forward(&[9.0, 0.500_001], &mut out);
        assert_eq!(out, [0.0, 1.0]);
        assert_eq!((t.num_nodes(), t.num_leaves(), t.depth(), t.num_constants()), (3, 2, 1, 3));
    }

    #[test]
    fn malformed_trees_are_refused() {
        let leaf = || Node::Leaf(Leaf::Action(0));
        let split = |a, b| Node::Split { guard: Guard::axis(0, 0.0), then: a, otherwise: b };
        assert!(DecisionTree::new(1, 1, vec![split(0, 1), leaf()]).is_err(), "a cycle");
        assert!(DecisionTree::new(1, 1, vec![split(1, 1), leaf()]).is_err(), "same child twice");
        assert!(DecisionTree::new(1, 1, vec![split(1, 2), leaf(), leaf(), leaf()]).is_err(), "an orphan");
        assert!(DecisionTree::new(1, 1, vec![Node::Leaf(Leaf::Action(1))]).is_err(), "action out of range");
        let far = Node::Split { guard: Guard::axis(3, 0.0), then: 1, otherwise: 2 };
        assert!(DecisionTree::new(1, 1, vec![far, leaf(), leaf()]).is_err(), "input out of range");
    }
}
