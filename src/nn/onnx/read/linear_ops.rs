//! The ops that compose into the pending affine map (Gemm, MatMul, Add, Sub, Mul, Div,
//! BatchNormalization at inference, Dropout) and Relu, which closes it into a layer.

use super::super::proto::*;
use super::values::*;
use super::Folder;
use crate::nn::LayerF64;

impl Folder {
    pub(super) fn relu(&mut self, v: Affine) -> Result<Affine, String> {
        if v.base != self.layers.len() {
            return Err("it reads a value from before another ReLU layer: the network is not a chain".into());
        }
        if v.is_identity() && self.layers.last().is_some_and(|l| l.relu) {
            return Ok(v); // relu(relu(x)) = relu(x)
        }
        let n = v.n();
        if n > MAX_WIDTH {
            return Err(format!("a layer of {n} units; at most {MAX_WIDTH} are read"));
        }
        self.layers.push(LayerF64 { n_in: v.d, n_out: n, w: v.w, b: v.b, relu: true });
        Ok(Affine::identity(n, v.shape, self.layers.len()))
    }

    pub(super) fn gemm(&self, n: &NodeProto) -> Result<Value, String> {
        let Value::Var(a) = self.get(n, 0)?.clone() else {
            return Err("input A must depend on the network's input (B and C constants)".into());
        };
        let b = self.konst(n, 1).map_err(|_| "input B must be a constant (the weights)".to_string())?;
        let c = self.opt_const(n, 2).map_err(|_| "input C must be a constant (the bias)".to_string())?;
        let (alpha, beta) = (attr_f(n, "alpha", 1.0), attr_f(n, "beta", 1.0));
        let (ta, tb) = (attr_i(n, "transA", 0) != 0, attr_i(n, "transB", 0) != 0);
        if a.shape.len() != 2 || b.shape.len() != 2 {
            return Err(format!("A {:?} and B {:?} must be 2-D", a.shape, b.shape));
        }
        let (rows, k) = if ta { (a.shape[1], a.shape[0]) } else { (a.shape[0], a.shape[1]) };
        if rows != 1 {
            return Err(format!("A has {rows} rows; one sample (batch 1) is read"));
        }
        let (bk, m) = if tb { (b.shape[1], b.shape[0]) } else { (b.shape[0], b.shape[1]) };
        if bk != k {
            return Err(format!("A has {k} columns but B has {bk} rows"));
        }
        if m > MAX_WIDTH {
            return Err(format!("{m} outputs; at most {MAX_WIDTH} are read"));
        }
        // y_j = alpha Σ_i a_i B'[i, j] + beta C_j, B' = B or Bᵀ
        let mut w = vec![0.0; m * k];
        for j in 0..m {
            for i in 0..k {
                let bij = if tb { b.data[j * k + i] } else { b.data[i * m + j] };
                w[j * k + i] = alpha * bij;
            }
        }
        let bias = match c {
            Some(c) => {
                let s = broadcast(&[1, m], &c.shape)?;
                if s != [1, m] {
                    return Err(format!("C {:?} does not broadcast to [1, {m}]", c.shape));
                }
                broadcast_to(c, &[1, m]).iter().map(|v| beta * v).collect()
            }
            None => vec![0.0; m],
        };
        Ok(Value::Var(a.map(&w, m, &bias, vec![1, m])))
    }

    pub(super) fn matmul(&self, n: &NodeProto) -> Result<Value, String> {
        match (self.get(n, 0)?, self.get(n, 1)?) {
            (Value::Var(a), Value::Const(b)) => {
                let k = *a.shape.last().ok_or("A is a scalar")?;
                if b.shape.len() != 2 || b.shape[0] != k {
                    return Err(format!("B {:?} must be 2-D with {k} rows (A is {:?})", b.shape, a.shape));
                }
                if a.n() != k {
                    return Err(format!("A {:?} holds more than one row; one sample (batch 1) is read", a.shape));
                }
                let m = b.shape[1];
                if m > MAX_WIDTH {
                    return Err(format!("{m} outputs; at most {MAX_WIDTH} are read"));
                }
                let w: Vec<f64> =
                    (0..m).flat_map(|j| (0..k).map(move |i| (i, j))).map(|(i, j)| b.data[i * m + j]).collect();
                let mut shape = a.shape.clone();
                *shape.last_mut().expect("rank >= 1") = m;
                Ok(Value::Var(a.map(&w, m, &vec![0.0; m], shape)))
            }
            (Value::Const(w), Value::Var(x)) => {
                let k = x.n();
                let ok_shape = x.shape.len() == 1 || (x.shape.len() >= 2 && x.shape[x.shape.len() - 1] == 1);
                if w.shape.len() != 2 || w.shape[1] != k || !ok_shape {
                    return Err(format!(
                        "A {:?} must be 2-D with {k} columns against B {:?} (a column)",
                        w.shape, x.shape
                    ));
                }
                let m = w.shape[0];
                if m > MAX_WIDTH {
                    return Err(format!("{m} outputs; at most {MAX_WIDTH} are read"));
                }
                // [k] -> [m]; [..., k, 1] -> [..., m, 1] (numpy's matmul keeps the batch dims)
                let mut shape = x.shape.clone();
                let r = shape.len();
                shape[if r == 1 { 0 } else { r - 2 }] = m;
                Ok(Value::Var(x.map(&w.data, m, &vec![0.0; m], shape)))
            }
            (Value::Var(_), Value::Var(_)) => {
                Err("a product of two values that depend on the input is not linear".into())
            }
            (Value::Const(_), Value::Const(_)) => Err("MatMul of two constants is not read".into()),
        }
    }

    pub(super) fn arith(&self, n: &NodeProto, op: &str) -> Result<Value, String> {
        let (x, y) = (self.get(n, 0)?.clone(), self.get(n, 1)?.clone());
        let apply = |a: f64, b: f64| match op {
            "Add" => a + b,
            "Sub" => a - b,
            "Mul" => a * b,
            _ => a / b,
        };
        match (x, y) {
            (Value::Const(a), Value::Const(b)) => {
                let s = broadcast(&a.shape, &b.shape)?;
                checked_numel(&s)?;
                let (va, vb) = (broadcast_to(&a, &s), broadcast_to(&b, &s));
                Ok(Value::Const(Tensor { data: va.iter().zip(&vb).map(|(p, q)| apply(*p, *q)).collect(), shape: s }))
            }
            (Value::Var(v), Value::Const(c)) => {
                let cv = var_const(&v, &c)?;
                if op == "Div" && cv.contains(&0.0) {
                    return Err("division by a zero constant".into());
                }
                Ok(Value::Var(match op {
                    "Add" | "Sub" => v.rows_with(&cv, |w, _| w, apply),
                    _ => v.rows_with(&cv, apply, apply),
                }))
            }
            (Value::Const(c), Value::Var(v)) => {
                let cv = var_const(&v, &c)?;
                Ok(Value::Var(match op {
                    "Add" => v.rows_with(&cv, |w, _| w, |b, c| c + b),
                    "Sub" => v.rows_with(&cv, |w, _| -w, |b, c| c - b),
                    "Mul" => v.rows_with(&cv, |w, c| c * w, |b, c| c * b),
                    _ => return Err("a constant divided by a value that depends on the input is not linear".into()),
                }))
            }
            (Value::Var(a), Value::Var(b)) => {
                if !matches!(op, "Add" | "Sub") {
                    return Err(format!("{op} of two values that depend on the input is not linear"));
                }
                if a.base != b.base || a.shape != b.shape {
                    return Err(
                        "the two operands come from different layers or shapes: the network is not a chain".into()
                    );
                }
                let mut out = a.clone();
                out.w.iter_mut().zip(&b.w).for_each(|(p, q)| *p = apply(*p, *q));
                out.b.iter_mut().zip(&b.b).for_each(|(p, q)| *p = apply(*p, *q));
                Ok(Value::Var(out))
            }
        }
    }
}

impl Folder {
    /// `BatchNormalization` at inference: `scale (x - mean) / sqrt(var + epsilon) + B` per
    /// channel (axis 1), an affine map folded into the pending one.
    pub(super) fn batch_norm(&self, n: &NodeProto) -> Result<Value, String> {
        if attr_i(n, "training_mode", 0) != 0 {
            return Err("training_mode = 1 (batch statistics) is not an inference network".into());
        }
        if n.output.iter().skip(1).any(|o| !o.is_empty()) {
            return Err("it outputs running statistics (a training graph)".into());
        }
        let Value::Var(x) = self.get(n, 0)?.clone() else {
            return Err("input X must depend on the network's input".into());
        };
        let eps = attr_f(n, "epsilon", 1e-5);
        if x.shape.len() < 2 {
            return Err(format!("X {:?} has no channel axis (axis 1)", x.shape));
        }
        let c = x.shape[1];
        let mut params = Vec::with_capacity(4);
        for (k, what) in [(1, "scale"), (2, "B"), (3, "input_mean"), (4, "input_var")] {
            let t = self.konst(n, k).map_err(|_| format!("input {what} must be a constant"))?;
            if t.data.len() != c {
                return Err(format!("input {what} has {} values for {c} channels", t.data.len()));
            }
            params.push(t.data.clone());
        }
        let (scale, shift, mean, var) = (&params[0], &params[1], &params[2], &params[3]);
        if let Some(v) = var.iter().find(|v| (**v + eps).is_nan() || **v + eps <= 0.0) {
            return Err(format!("a variance {v} with epsilon {eps} is not positive"));
        }
        // element e of [1, C, ...] is in channel (e / inner) % C
        let inner: usize = x.shape[2..].iter().product();
        let channel = |e: usize| (e / inner.max(1)) % c;
        let gain: Vec<f64> = (0..x.n()).map(|e| scale[channel(e)] / (var[channel(e)] + eps).sqrt()).collect();
        let offset: Vec<f64> = (0..x.n()).map(|e| shift[channel(e)] - gain[e] * mean[channel(e)]).collect();
        let scaled = x.rows_with(&gain, |w, g| w * g, |b, g| b * g);
        Ok(Value::Var(scaled.rows_with(&offset, |w, _| w, |b, o| b + o)))
    }

    /// `Dropout` at inference: the identity (a mask output, or a training mode that is not a
    /// constant false, is refused).
    pub(super) fn dropout(&self, n: &NodeProto) -> Result<Value, String> {
        if n.output.iter().skip(1).any(|o| !o.is_empty()) {
            return Err("its mask output is used (a training graph)".into());
        }
        if let Some(t) = self.opt_const(n, 2).map_err(|_| "input training_mode must be a constant".to_string())? {
            if t.data.iter().any(|v| *v != 0.0) {
                return Err("training_mode is true (dropout is applied)".into());
            }
        }
        self.get(n, 0).cloned()
    }
}

/// A constant broadcast against a variable that it must not enlarge: one value per element.
pub(super) fn var_const(v: &Affine, c: &Tensor) -> Result<Vec<f64>, String> {
    let s = broadcast(&v.shape, &c.shape)?;
    if numel(&s) != v.n() {
        return Err(format!("the constant {:?} would broadcast the value {:?} to {s:?}", c.shape, v.shape));
    }
    Ok(broadcast_to(c, &s))
}
