//! The ops that reshape or compute shapes: Flatten, Reshape, Squeeze, Unsqueeze, Transpose,
//! and shape arithmetic on constants (Shape, Gather, Concat, Cast).

use super::super::proto::*;
use super::values::*;
use super::Folder;

impl Folder {
    /// The ops that only reshape a value (its element order unchanged).
    pub(super) fn reshape_op(&self, n: &NodeProto, op: &str) -> Result<Value, String> {
        match op {
            "Flatten" => {
                let v = self.get(n, 0)?.clone();
                let s = shape_of(&v);
                let r = s.len() as i64;
                let mut axis = attr_i(n, "axis", 1);
                if axis < 0 {
                    axis += r;
                }
                if !(0..=r).contains(&axis) {
                    return Err(format!("axis {axis} is out of range for rank {r}"));
                }
                let a = axis as usize;
                Ok(reshaped(v, vec![numel(&s[..a]), numel(&s[a..])]))
            }
            "Reshape" => {
                let v = self.get(n, 0)?.clone();
                let target = self.konst(n, 1)?.data.clone();
                let s = shape_of(&v);
                let new = reshape_target(&s, &target, attr_i(n, "allowzero", 0) != 0)?;
                Ok(reshaped(v, new))
            }
            "Squeeze" => {
                let v = self.get(n, 0)?.clone();
                let s = shape_of(&v);
                let axes = self.axes(n, s.len())?;
                let mut new = Vec::new();
                for (k, d) in s.iter().enumerate() {
                    let listed = axes.as_ref().is_some_and(|a| a.contains(&k));
                    if listed && *d != 1 {
                        return Err(format!("dimension {k} has size {d}, not 1"));
                    }
                    if !(listed || axes.is_none() && *d == 1) {
                        new.push(*d);
                    }
                }
                Ok(reshaped(v, new))
            }
            "Unsqueeze" => {
                let v = self.get(n, 0)?.clone();
                let s = shape_of(&v);
                let raw = match self.opt_const(n, 1)? {
                    Some(t) => t.data.iter().map(|x| *x as i64).collect(),
                    None => attr_ints(n, "axes"),
                };
                let r = (s.len() + raw.len()) as i64;
                let mut axes: Vec<usize> = raw
                    .iter()
                    .map(|a| if *a < 0 { a + r } else { *a })
                    .map(|a| {
                        usize::try_from(a).ok().filter(|a| (*a as i64) < r).ok_or(format!("axis {a} is out of range"))
                    })
                    .collect::<Result<_, _>>()?;
                axes.sort_unstable();
                let mut new = s.clone();
                for a in axes {
                    new.insert(a, 1);
                }
                Ok(reshaped(v, new))
            }
            "Transpose" => {
                let v = self.get(n, 0)?.clone();
                let s = shape_of(&v);
                let perm: Vec<usize> = match attr_ints(n, "perm") {
                    p if p.is_empty() => (0..s.len()).rev().collect(),
                    p => p.iter().map(|x| *x as usize).collect(),
                };
                let mut sorted = perm.clone();
                sorted.sort_unstable();
                if sorted != (0..s.len()).collect::<Vec<_>>() {
                    return Err(format!("perm {perm:?} is not a permutation of rank {}", s.len()));
                }
                let new: Vec<usize> = perm.iter().map(|p| s[*p]).collect();
                match v {
                    Value::Const(t) => Ok(Value::Const(transpose(&t, &perm))),
                    Value::Var(a) => {
                        // a transpose that only moves size-1 dimensions keeps the element order
                        let order: Vec<usize> = perm.iter().copied().filter(|p| s[*p] != 1).collect();
                        if order.windows(2).any(|w| w[0] > w[1]) {
                            return Err("a Transpose that reorders the network's values is not read".into());
                        }
                        Ok(Value::Var(Affine { shape: new, ..a }))
                    }
                }
            }
            _ => unreachable!("dispatched by node"),
        }
    }

    /// Shape arithmetic on constants (what `x.view(x.size(0), -1)` exports).
    pub(super) fn shape_arith(&self, n: &NodeProto, op: &str) -> Result<Value, String> {
        match op {
            "Shape" => {
                let s = shape_of(self.get(n, 0)?);
                let r = s.len() as i64;
                let clampi = |x: i64| (if x < 0 { x + r } else { x }).clamp(0, r) as usize;
                let (a, b) = (clampi(attr_i(n, "start", 0)), clampi(attr_i(n, "end", r)));
                let data: Vec<f64> = s[a..b.max(a)].iter().map(|d| *d as f64).collect();
                Ok(Value::Const(Tensor { shape: vec![data.len()], data }))
            }
            "Gather" => {
                let (data, idx) = (self.konst(n, 0)?, self.konst(n, 1)?);
                if data.shape.len() != 1 || attr_i(n, "axis", 0) != 0 {
                    return Err("only Gather of a 1-D constant along axis 0 is read".into());
                }
                let len = data.data.len() as i64;
                let out: Vec<f64> = idx
                    .data
                    .iter()
                    .map(|i| {
                        let i = *i as i64;
                        let j = if i < 0 { i + len } else { i };
                        (0..len).contains(&j).then(|| data.data[j as usize]).ok_or(format!("index {i} is out of range"))
                    })
                    .collect::<Result<_, _>>()?;
                Ok(Value::Const(Tensor { shape: idx.shape.clone(), data: out }))
            }
            "Concat" => {
                let mut data = Vec::new();
                for k in 0..n.input.len() {
                    let t = self
                        .konst(n, k)
                        .map_err(|_| "only Concat of constants (shape arithmetic) is read".to_string())?;
                    if t.shape.len() > 1 {
                        return Err("only Concat of 1-D constants is read".into());
                    }
                    data.extend_from_slice(&t.data);
                }
                Ok(Value::Const(Tensor { shape: vec![data.len()], data }))
            }
            "Cast" => {
                let to = attr_i(n, "to", FLOAT as i64) as i32;
                match self.get(n, 0)?.clone() {
                    Value::Const(mut t) => {
                        match to {
                            INT32 | INT64 => t.data.iter_mut().for_each(|v| *v = v.trunc()),
                            FLOAT => t.data.iter_mut().for_each(|v| *v = *v as f32 as f64),
                            DOUBLE => {}
                            other => return Err(format!("Cast to data type {other} is not read")),
                        }
                        Ok(Value::Const(t))
                    }
                    Value::Var(v) if to == FLOAT => Ok(Value::Var(v)),
                    Value::Var(_) => Err(format!("the network's values must stay float32 (Cast to {to})")),
                }
            }
            _ => unreachable!("dispatched by node"),
        }
    }
    /// Squeeze's axes (an input from opset 13, an attribute before), normalized; `None`: all.
    pub(super) fn axes(&self, n: &NodeProto, rank: usize) -> Result<Option<Vec<usize>>, String> {
        let raw: Vec<i64> = match self.opt_const(n, 1)? {
            Some(t) => t.data.iter().map(|x| *x as i64).collect(),
            None => attr_ints(n, "axes"),
        };
        if raw.is_empty() {
            return Ok(None);
        }
        let r = rank as i64;
        raw.iter()
            .map(|a| {
                let b = if *a < 0 { a + r } else { *a };
                (0..r).contains(&b).then_some(b as usize).ok_or(format!("axis {a} is out of range for rank {rank}"))
            })
            .collect::<Result<_, _>>()
            .map(Some)
    }
}

pub(super) fn shape_of(v: &Value) -> Vec<usize> {
    match v {
        Value::Const(t) => t.shape.clone(),
        Value::Var(a) => a.shape.clone(),
    }
}

pub(super) fn reshaped(v: Value, shape: Vec<usize>) -> Value {
    match v {
        Value::Const(t) => Value::Const(Tensor { shape, ..t }),
        Value::Var(a) => Value::Var(Affine { shape, ..a }),
    }
}

/// Reshape's target: 0 copies a dimension (unless `allowzero`), -1 is inferred.
pub(super) fn reshape_target(s: &[usize], target: &[f64], allowzero: bool) -> Result<Vec<usize>, String> {
    let total = numel(s);
    let mut out = Vec::with_capacity(target.len());
    let mut infer = None;
    for (k, t) in target.iter().enumerate() {
        match *t as i64 {
            -1 if infer.is_none() => {
                infer = Some(k);
                out.push(1);
            }
            0 if !allowzero => out.push(*s.get(k).ok_or(format!("dimension {k} to copy does not exist"))?),
            d if d >= 0 => out.push(d as usize),
            d => return Err(format!("target dimension {d} is not read")),
        }
    }
    let known = checked_numel(&out)?;
    if let Some(k) = infer {
        if known == 0 || total % known != 0 {
            return Err(format!("cannot reshape {s:?} to {target:?}"));
        }
        out[k] = total / known;
    }
    if numel(&out) != total {
        return Err(format!("cannot reshape {s:?} ({total} values) to {out:?}"));
    }
    Ok(out)
}

pub(super) fn transpose(t: &Tensor, perm: &[usize]) -> Tensor {
    let r = t.shape.len();
    let new: Vec<usize> = perm.iter().map(|p| t.shape[*p]).collect();
    let mut strides = vec![1usize; r];
    for k in (0..r.saturating_sub(1)).rev() {
        strides[k] = strides[k + 1] * t.shape[k + 1];
    }
    let n = numel(&new);
    let mut data = Vec::with_capacity(n);
    let mut idx = vec![0usize; r];
    for _ in 0..n {
        data.push(t.data[(0..r).map(|k| idx[k] * strides[perm[k]]).sum::<usize>()]);
        for k in (0..r).rev() {
            idx[k] += 1;
            if idx[k] < new[k] {
                break;
            }
            idx[k] = 0;
        }
    }
    Tensor { shape: new, data }
}
