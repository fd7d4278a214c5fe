"""Verification and export of networks and policies (the CLI's ``verify`` and ``export``)."""

from __future__ import annotations

import os
from typing import Any, Sequence

from . import _native


def verify(net_path: str | os.PathLike, lo: Sequence[float], hi: Sequence[float], method: str = "exact",
           samples: int = 10_000, max_boxes: int = 200_000) -> list[dict[str, Any]]:
    """The range of every output of a network (policy JSON, network JSON, NNet or ONNX) over
    the box ``lo..hi``: one dict per output with ``min``, ``max``, ``argmin``, ``argmax`` and
    ``exact`` (sound bounds closed to the true extremes). ``method``: ``exact``, ``bayesopt``
    or ``random`` (``samples`` points; a lower estimate)."""
    return _native.verify_box(os.fspath(net_path), [float(v) for v in lo], [float(v) for v in hi],
                              method, samples, max_boxes)


def verify_vnnlib(onnx: str | os.PathLike, vnnlib: str | os.PathLike, timeout: float | None = None,
                  max_boxes: int = 10_000_000) -> dict[str, Any]:
    """Decide a VNN-LIB property on a network as VNN-COMP does: a dict with ``answer``
    (``sat``, ``unsat``, ``timeout`` or ``unknown``), ``how``, ``seconds``, ``disjuncts``, ``boxes``
    (the boxes input splitting bounded), and
    for ``sat`` the counterexample ``x`` and the network's outputs ``y`` there."""
    return _native.verify_vnnlib(os.fspath(onnx), os.fspath(vnnlib), timeout, max_boxes)


def export(policy: str | os.PathLike, formats: Sequence[str] | str = (), out_dir: str | os.PathLike = "export",
           decimals: int | None = None, env: str | None = None) -> list[str]:
    """Write a policy as programs and for verification tools (``python``, ``c``, ``rust``,
    ``onnx``, ``nnet``, ``vnnlib``; empty: every one that applies) into ``out_dir``; returns
    the paths written. ``decimals`` rounds the programs' constants; ``env`` reads a bare
    network (an SB3 policy's ONNX, say) as a policy of that env."""
    if isinstance(formats, str):
        formats = [f for f in formats.split(",") if f.strip()]
    files = _native.export(os.fspath(policy), list(formats), os.fspath(out_dir), decimals, env)
    return [os.fspath(f) for f in files]
