#!/usr/bin/env python3
"""Generate VNN-COMP-style instances (ONNX networks as real tools write them, VNN-LIB
properties) with reference answers from the big-M MILP of tests/fixtures/make_verify_milp.py.

Run:  pip install torch onnx onnxruntime scipy numpy
      python3 benches/vnncomp/make_instances.py --out runs/vnncomp-generated --count 300
      python3 benches/vnncomp/make_instances.py --out tests/fixtures/vnncomp --count 40 --small

Networks: 2-8 inputs, one or two hidden ReLU layers of up to 256 units, 2-5 outputs; random
(Gaussian, fan-in scaled) or trained-like (a few hundred Adam steps fitting a random teacher).
Each is written in one of six styles, cycling:
  0 torch.nn.Sequential (Gemm, Relu; dynamic batch)
  1 input normalization and x.view(x.size(0), -1) (Sub, Div, Shape, Gather, Unsqueeze,
    Concat, Reshape, Gemm)
  2 b + x @ W (MatMul with the weights on the right, the bias as Add's first operand)
  3 W @ x (Unsqueeze, MatMul with the weights on the left, Squeeze, Add), torch.nn.Flatten
  4 hand-written: Gemm with transA/transB/alpha/beta, raw_data and typed initializers,
    Constant and Identity nodes, Mul by a constant, batch dimension 1, opset 11 attributes
  5 like 0, gzipped (.onnx.gz) with a gzipped property (.vnnlib.gz)
Marabou 2.0's ONNX reader fails on styles 1 (no Div, Shape, Gather), 3 (its MatMul broadcast) and
4 (Mul by a scalar): for those it gets `*.marabou.onnx`, the same network as Gemm and Relu with
the normalization folded into the first layer in float64 and rounded once to float32 (style 4's
scales are powers of two: exact); the instances keep a margin far above that rounding.

Properties (the VNN-LIB convention: `sat` means some input of the box satisfies them):
  argmax   Y_k >= Y_j for every other j (action k is the argmax somewhere)
  bound    Y_j >= c (or <= c), c beyond or inside the exact range by a margin
  or       a disjunction of two bounds on different outputs
The MILP computes s* = max over the box of min_k -(a_k . y + c_k) per disjunct; instances with
|s*| below MARGIN (relative) are redrawn, so every answer is robust to float32 rounding.
Writes DIR/onnx/*.onnx, DIR/vnnlib/*.vnnlib, DIR/instances.csv (onnx,vnnlib,timeout) and
DIR/reference.csv (onnx,vnnlib,milp,margin,milp_seconds,marabou_onnx).
"""
import argparse
import csv
import gzip
import os
import sys
import time

import numpy as np
import onnx
import torch
from onnx import TensorProto, helper, numpy_helper
from scipy.optimize import Bounds, LinearConstraint, milp

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tests", "fixtures"))
from make_verify_milp import encode, random_layers  # noqa: E402

MARGIN = 1e-3
TIMEOUT = 60
MILP_TIME_LIMIT = 30.0
# MILP seconds one network may use before the generator moves on to the next
NET_MILP_BUDGET = 90.0


def trained_layers(rng, sizes, seed):
    """A network fitted for a few hundred Adam steps to a random teacher's outputs."""
    torch.manual_seed(seed)
    mods = []
    for k in range(len(sizes) - 1):
        mods.append(torch.nn.Linear(sizes[k], sizes[k + 1]))
        if k + 1 < len(sizes) - 1:
            mods.append(torch.nn.ReLU())
    net = torch.nn.Sequential(*mods)
    teacher = random_layers(rng, [sizes[0], 32, sizes[-1]])
    x = rng.uniform(-2, 2, size=(2048, sizes[0])).astype(np.float32)
    y = forward(teacher, x.astype(np.float64)).astype(np.float32)
    opt = torch.optim.Adam(net.parameters(), lr=3e-3)
    xt, yt = torch.from_numpy(x), torch.from_numpy(y)
    for _ in range(300):
        opt.zero_grad()
        loss = ((net(xt) - yt) ** 2).mean()
        loss.backward()
        opt.step()
    lin = [m for m in net if isinstance(m, torch.nn.Linear)]
    return [{"w": m.weight.detach().numpy().astype(np.float32), "b": m.bias.detach().numpy().astype(np.float32),
             "relu": k + 1 < len(lin)} for k, m in enumerate(lin)]


def forward(layers, x):
    a = x
    for L in layers:
        a = a @ L["w"].astype(np.float64).T + L["b"].astype(np.float64)
        if L["relu"]:
            a = np.maximum(a, 0)
    return a


class Torch(torch.nn.Module):
    """The network as a torch module in one of the export styles."""

    def __init__(self, layers, style, mean=None, std=None):
        super().__init__()
        self.style = style
        self.ws = torch.nn.ParameterList([torch.nn.Parameter(torch.from_numpy(L["w"].copy())) for L in layers])
        self.bs = torch.nn.ParameterList([torch.nn.Parameter(torch.from_numpy(L["b"].copy())) for L in layers])
        self.relu = [L["relu"] for L in layers]
        if mean is not None:
            self.register_buffer("mean", torch.from_numpy(mean))
            self.register_buffer("std", torch.from_numpy(std))
        self.flatten = torch.nn.Flatten()

    def forward(self, x):
        if self.style == 1:
            x = (x - self.mean) / self.std
            x = x.view(x.size(0), -1)
        if self.style == 3:
            x = self.flatten(x)
        for w, b, r in zip(self.ws, self.bs, self.relu):
            if self.style == 2:
                x = b + torch.matmul(x, w.t().contiguous())
            elif self.style == 3:
                x = torch.matmul(w, x.unsqueeze(-1)).squeeze(-1) + b
            else:
                x = torch.nn.functional.linear(x, w, b)
            if r:
                x = torch.relu(x)
        return x


def export_torch(module, n_in, path):
    torch.onnx.export(module, torch.zeros(1, n_in), path, dynamo=False, input_names=["input"],
                      output_names=["output"], dynamic_axes={"input": {0: "batch"}, "output": {0: "batch"}},
                      opset_version=17)


def export_handwritten(layers, scale, path):
    """Gemm with transA (the input as a column), transB, alpha and beta; a Constant and an
    Identity; Mul by a constant at the end; initializers alternately in raw_data and float_data."""
    nodes, inits = [], []
    n_in = layers[0]["w"].shape[1]
    cur = "input"
    nodes.append(helper.make_node("Identity", ["input"], ["x_id"], name="identity"))
    nodes.append(helper.make_node("Transpose", ["x_id"], ["x_col"], name="to_column", perm=[1, 0]))
    cur = "x_col"
    for k, L in enumerate(layers):
        alpha = 2.0 if k == 0 else 1.0
        beta = 0.5 if k == 0 else 1.0
        w = L["w"] / np.float32(alpha)
        b = L["b"] / np.float32(beta)
        if k == 0:
            # (x_col)ᵀ · (wᵀ): transA on the column input, B stored as [n_in, n_out]
            wt = numpy_helper.from_array(np.ascontiguousarray(w.T), f"W{k}")
            attrs = dict(transA=1, transB=0, alpha=alpha, beta=beta)
        else:
            wt = helper.make_tensor(f"W{k}", TensorProto.FLOAT, w.shape, w.flatten().tolist())
            attrs = dict(transA=0, transB=1, alpha=alpha, beta=beta)
        inits.append(wt)
        if k == 1:
            nodes.append(helper.make_node("Constant", [], [f"B{k}"], name=f"bias{k}",
                                          value=numpy_helper.from_array(b.astype(np.float32), f"B{k}v")))
        else:
            inits.append(numpy_helper.from_array(b.astype(np.float32), f"B{k}"))
        nodes.append(helper.make_node("Gemm", [cur, f"W{k}", f"B{k}"], [f"g{k}"], name=f"gemm{k}", **attrs))
        cur = f"g{k}"
        if L["relu"]:
            nodes.append(helper.make_node("Relu", [cur], [f"r{k}"], name=f"relu{k}"))
            cur = f"r{k}"
    inits.append(numpy_helper.from_array(np.array([scale], dtype=np.float32), "scale"))
    nodes.append(helper.make_node("Mul", [cur, "scale"], ["output"], name="scale_out"))
    n_out = layers[-1]["w"].shape[0]
    g = helper.make_graph(nodes, "handwritten", [helper.make_tensor_value_info("input", TensorProto.FLOAT, [1, n_in])],
                          [helper.make_tensor_value_info("output", TensorProto.FLOAT, [1, n_out])], inits)
    m = helper.make_model(g, opset_imports=[helper.make_opsetid("", 11)], producer_name="make_instances.py")
    m.ir_version = 7
    onnx.checker.check_model(m)
    onnx.save(m, path)


def export_gemm(layers, path):
    """The canonical form (Gemm, Relu), for Marabou where the style has ops it does not read."""
    nodes, inits = [], []
    cur = "input"
    for k, L in enumerate(layers):
        inits += [numpy_helper.from_array(L["w"], f"W{k}"), numpy_helper.from_array(L["b"], f"B{k}")]
        nodes.append(helper.make_node("Gemm", [cur, f"W{k}", f"B{k}"], [f"g{k}"], transB=1))
        cur = f"g{k}"
        if L["relu"]:
            nodes.append(helper.make_node("Relu", [cur], [f"r{k}"]))
            cur = f"r{k}"
    nodes[-1].output[0] = "output"
    n_in, n_out = layers[0]["w"].shape[1], layers[-1]["w"].shape[0]
    g = helper.make_graph(nodes, "gemm", [helper.make_tensor_value_info("input", TensorProto.FLOAT, [1, n_in])],
                          [helper.make_tensor_value_info("output", TensorProto.FLOAT, [1, n_out])], inits)
    m = helper.make_model(g, opset_imports=[helper.make_opsetid("", 13)])
    m.ir_version = 8
    onnx.save(m, path)


def milp_margin(layers, lo, hi, cons):
    """s* = max over the box of min_k -(a_k . y + c_k), by the big-M MILP."""
    lb, ub, integ, rows, rlo, rhi, out = encode(layers, lo, hi)
    s = len(lb)
    lb.append(-1e6); ub.append(1e6); integ.append(0)
    for a, c in cons:
        # a . y + s <= -c
        row = {s: 1.0}
        for j, v in enumerate(a):
            if v != 0:
                row[out[j]] = row.get(out[j], 0.0) + v
        rows.append(row); rlo.append(-np.inf); rhi.append(-c)
    A = np.zeros((len(rows), len(lb)))
    for r, row in enumerate(rows):
        for j, v in row.items():
            A[r, j] = v
    cost = np.zeros(len(lb)); cost[s] = -1.0
    res = milp(cost, constraints=LinearConstraint(A, rlo, rhi), integrality=np.array(integ), bounds=Bounds(lb, ub),
               options={"mip_rel_gap": 1e-9, "presolve": True, "time_limit": MILP_TIME_LIMIT})
    if res.status != 0 or res.x is None:
        return None
    return -res.fun


def num(v):
    s = repr(float(v))
    return s if ("." in s or "e" in s or "inf" in s) else s + ".0"


def vnnlib_text(lo, hi, n_out, disjuncts, title):
    """disjuncts: lists of (a, c) meaning a . y + c <= 0."""
    lines = [f"; {title}"]
    lines += [f"(declare-const X_{i} Real)" for i in range(len(lo))]
    lines += [f"(declare-const Y_{j} Real)" for j in range(n_out)]
    for i, (l, h) in enumerate(zip(lo, hi)):
        lines.append(f"(assert (>= X_{i} {num(l)}))")
        lines.append(f"(assert (<= X_{i} {num(h)}))")

    def atom(a, c):
        terms = [(j, v) for j, v in enumerate(a) if v != 0]
        if len(terms) == 1 and abs(terms[0][1]) == 1.0:
            j, v = terms[0]
            # v y_j + c <= 0  ->  y_j <= -c (v = 1) or y_j >= c (v = -1)
            return f"(<= Y_{j} {num(-c)})" if v > 0 else f"(>= Y_{j} {num(c)})"
        if len(terms) == 2 and c == 0 and sorted(v for _, v in terms) == [-1.0, 1.0]:
            p = [j for j, v in terms if v > 0][0]
            q = [j for j, v in terms if v < 0][0]
            return f"(<= Y_{p} Y_{q})"
        raise ValueError("unexpected atom")

    if len(disjuncts) == 1:
        for a, c in disjuncts[0]:
            lines.append(f"(assert {atom(a, c)})")
    else:
        parts = ["(and " + " ".join(atom(a, c) for a, c in d) + ")" for d in disjuncts]
        lines.append("(assert (or " + "\n            ".join(parts) + "))")
    return "\n".join(lines) + "\n"


def exact_extreme(layers, lo, hi, j, sign):
    """max of sign * y_j over the box (MILP)."""
    n_out = layers[-1]["w"].shape[0]
    a = np.zeros(n_out); a[j] = -sign
    # s* = max min(-(a . y + 0)) = max sign * y_j
    return milp_margin(layers, lo, hi, [(a, 0.0)])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="runs/vnncomp-generated")
    ap.add_argument("--count", type=int, default=300)
    ap.add_argument("--per-net", type=int, default=5)
    ap.add_argument("--seed", type=int, default=20261215)
    ap.add_argument("--small", action="store_true", help="hidden layers of at most 32 units (the CI subset)")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    os.makedirs(os.path.join(args.out, "onnx"), exist_ok=True)
    os.makedirs(os.path.join(args.out, "vnnlib"), exist_ok=True)
    widths = [8, 16, 32] if args.small else [8, 16, 32, 64, 128, 256]
    instances, reference = [], []
    net_id = 0
    t_start = time.time()
    while len(instances) < args.count:
        style = net_id % 6
        n_in = int(rng.integers(2, 9))
        hidden = [int(rng.choice(widths)) for _ in range(int(rng.integers(1, 3)))]
        n_out = int(rng.integers(2, 6))
        sizes = [n_in] + hidden + [n_out]
        trained = net_id % 2 == 1
        layers = trained_layers(rng, sizes, args.seed + net_id) if trained else random_layers(rng, sizes)
        name = f"net{net_id:03d}_{'trained' if trained else 'random'}_{'x'.join(map(str, sizes))}_s{style}"
        onnx_rel = f"onnx/{name}.onnx" + (".gz" if style == 5 else "")
        onnx_path = os.path.join(args.out, onnx_rel)
        marabou_rel = onnx_rel
        # the function the MILP sees: the layers, with the style's normalization or scale folded
        ref_layers = [dict(L) for L in layers]
        mean = std = None
        if style == 1:
            mean = rng.uniform(-1, 1, size=n_in).astype(np.float32)
            std = rng.uniform(0.5, 2.0, size=n_in).astype(np.float32)
        if style in (0, 2, 3, 5, 1):
            module = Torch(layers, style if style != 5 else 0, mean, std).eval()
            tmp = onnx_path[:-3] if style == 5 else onnx_path
            export_torch(module, n_in, tmp)
            if style == 5:
                with open(tmp, "rb") as f, gzip.open(onnx_path, "wb") as g:
                    g.write(f.read())
                os.remove(tmp)
        scale = 1.0
        if style == 4:
            scale = float(rng.choice([0.5, 2.0, 4.0]))
            export_handwritten(layers, scale, onnx_path)
            ref_layers[-1] = dict(ref_layers[-1], w=layers[-1]["w"].astype(np.float64) * scale,
                                  b=layers[-1]["b"].astype(np.float64) * scale)
        if style == 1:
            # x' = (x - m) / s folded into layer 0 in f64
            w0 = layers[0]["w"].astype(np.float64) / std.astype(np.float64)
            b0 = layers[0]["b"].astype(np.float64) - w0 @ mean.astype(np.float64)
            ref_layers[0] = dict(layers[0], w=w0, b=b0)
        if style in (1, 3, 4):
            marabou_rel = f"onnx/{name}.marabou.onnx"
            folded = [dict(L, w=np.asarray(L["w"]).astype(np.float32), b=np.asarray(L["b"]).astype(np.float32))
                      for L in ref_layers]
            export_gemm(folded, os.path.join(args.out, marabou_rel))
        # check the export against the reference function with onnxruntime
        import onnxruntime as ort
        data = open(onnx_path, "rb").read()
        if onnx_path.endswith(".gz"):
            data = gzip.decompress(data)
        sess = ort.InferenceSession(data)
        xs = rng.uniform(-2, 2, size=(16, n_in)).astype(np.float32)
        got = np.concatenate([sess.run(None, {sess.get_inputs()[0].name: x[None]})[0] for x in xs])
        want = forward(ref_layers, xs.astype(np.float64))
        assert np.max(np.abs(got - want)) < 1e-3 * (1 + np.max(np.abs(want))), (name, np.max(np.abs(got - want)))
        made = 0
        tries = 0
        width_total = sum(hidden)
        net_t0 = time.time()
        while made < args.per_net and tries < 4 * args.per_net and len(instances) < args.count:
            if time.time() - net_t0 > NET_MILP_BUDGET:
                print(f"{name}: MILP budget spent after {made} instances", flush=True)
                break
            tries += 1
            center = rng.uniform(-1.5, 1.5, size=n_in)
            # boxes from tiny to wide; wide boxes only on small networks (the MILP must finish)
            top = 0.0 if width_total <= 64 else (-0.5 if width_total <= 256 else -1.2)
            half = 10 ** rng.uniform(-3, top) * rng.uniform(0.5, 1.0, size=n_in)
            lo, hi = center - half, center + half
            kind = ["argmax", "bound", "or"][int(rng.integers(0, 3))]
            t0 = time.time()
            if kind == "argmax":
                k = int(rng.integers(0, n_out))
                d = []
                for j in range(n_out):
                    if j != k:
                        a = np.zeros(n_out); a[j] = 1.0; a[k] = -1.0  # y_j - y_k <= 0
                        d.append((a, 0.0))
                disjuncts = [d]
                title = f"some input makes Y_{k} the argmax"
            else:
                atoms = []
                outs = rng.permutation(n_out)[: (2 if kind == "or" else 1)]
                for j in outs:
                    sign = float(rng.choice([1.0, -1.0]))  # Y_j >= c (sign 1) or Y_j <= c
                    ext = exact_extreme(ref_layers, lo, hi, int(j), sign)
                    if ext is None:
                        atoms = None
                        break
                    other = exact_extreme(ref_layers, lo, hi, int(j), -sign)
                    if other is None:
                        atoms = None
                        break
                    spread = ext + other  # max sign*y - min sign*y
                    delta = (0.02 + 0.2 * rng.uniform()) * max(spread, 1e-2) * float(rng.choice([1.0, -1.0]))
                    c = sign * (ext + delta)  # beyond the extreme (unsat) or inside it (sat)
                    a = np.zeros(n_out); a[int(j)] = -sign
                    atoms.append((a, sign * c))  # -sign*y_j + sign*c <= 0  <=>  sign*y_j >= sign*c
                if atoms is None:
                    continue
                disjuncts = [[at] for at in atoms]
                title = "output bounds: " + ", ".join(f"Y_{j}" for j in outs)
            margins = [milp_margin(ref_layers, lo, hi, d) for d in disjuncts]
            if any(m is None for m in margins):
                continue
            s_star = max(margins)
            scale_ref = 1.0 + np.max(np.abs(forward(ref_layers, np.array([center]))))
            if abs(s_star) < MARGIN * scale_ref:
                continue
            milp_s = time.time() - t0
            vname = f"{name}_p{made}_{kind}.vnnlib" + (".gz" if style == 5 else "")
            text = vnnlib_text(lo, hi, n_out, disjuncts, title)
            vpath = os.path.join(args.out, "vnnlib", vname)
            if style == 5:
                with gzip.open(vpath, "wt") as f:
                    f.write(text)
            else:
                with open(vpath, "w") as f:
                    f.write(text)
            answer = "sat" if s_star > 0 else "unsat"
            instances.append((onnx_rel, f"vnnlib/{vname}", TIMEOUT))
            reference.append((onnx_rel, f"vnnlib/{vname}", answer, f"{s_star:.6g}", f"{milp_s:.3f}", marabou_rel))
            made += 1
            print(f"[{len(instances)}/{args.count}] {vname}: {answer} (s* = {s_star:.4g}, MILP {milp_s:.2f} s)",
                  flush=True)
        net_id += 1
    with open(os.path.join(args.out, "instances.csv"), "w", newline="") as f:
        csv.writer(f).writerows(instances)
    with open(os.path.join(args.out, "reference.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["onnx", "vnnlib", "milp", "margin", "milp_seconds", "marabou_onnx"])
        w.writerows(reference)
    sats = sum(r[2] == "sat" for r in reference)
    print(f"{len(instances)} instances ({sats} sat, {len(instances) - sats} unsat) from {net_id} networks "
          f"in {time.time() - t_start:.0f} s: {args.out}")


if __name__ == "__main__":
    main()
