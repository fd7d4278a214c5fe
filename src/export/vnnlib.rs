//! VNN-LIB property files, one per hypercube and action (discrete) or output (continuous), so
//! that α,β-CROWN, Marabou or NNV can re-check a verification run on `policy.onnx`.
//!
//! Each file states the *negation* of what our verification claims, as VNN-LIB expects: a
//! solver answering `unsat` confirms the claim.
//! - Discrete, cube c, action a: "some state of c makes a the argmax" (`Y_a >= Y_b` for every
//!   other b). Where our report excluded a from the cube's action set (its exact argmax set
//!   when it has one, else the overlap rule), we claim `unsat`; elsewhere `unknown`.
//! - Continuous, cube c, output k: "some state of c puts Y_k outside the range we reported",
//!   widened by a margin for float32 solvers; we claim `unsat`.
//!
//! `instances.csv` lists `onnx,vnnlib,timeout` rows relative to the export directory, as
//! VNN-COMP benchmarks do; `expected.csv` lists our claim per file.

use crate::atomic_file::write_atomic;
use crate::envs::Space;
use crate::verify::grid::{Grid, GridReport};
use crate::verify::InputBox;
use std::fmt::Write;
use std::path::Path;

/// Per-solver time limit written into `instances.csv`, in seconds.
pub const TIMEOUT_S: u32 = 60;
/// Widening of reported continuous ranges: `margin = ABS + REL * |bound|`.
pub const MARGIN_ABS: f64 = 1e-5;
pub const MARGIN_REL: f64 = 1e-5;

/// What the properties are written from: the cubes of a grid, with the claims of a
/// verification report when one is given.
pub struct Properties<'a> {
    pub title: &'a str,
    pub space: &'a Space,
    pub n_outputs: usize,
    pub grid: &'a Grid,
    pub report: Option<&'a GridReport>,
}

/// What was written.
#[derive(Clone, Debug, serde::Serialize)]
pub struct VnnlibSummary {
    pub files: usize,
    /// Files whose claim is `unsat` (what a solver should confirm).
    pub claimed_unsat: usize,
}

fn num(v: f64) -> String {
    // plain decimal, no exponent (SMT-LIB decimals); f64 Display prints the shortest round trip
    let s = format!("{v}");
    if s.contains('.') {
        s
    } else {
        s + ".0"
    }
}

fn preamble(s: &mut String, title: &str, what: &str, bx: &InputBox, n_out: usize) {
    let _ = writeln!(s, "; {title}");
    let _ = writeln!(s, "; {what}");
    for i in 0..bx.len() {
        let _ = writeln!(s, "(declare-const X_{i} Real)");
    }
    for j in 0..n_out {
        let _ = writeln!(s, "(declare-const Y_{j} Real)");
    }
    for (i, (lo, hi)) in bx.iter().enumerate() {
        let _ = writeln!(s, "(assert (>= X_{i} {}))", num(*lo));
        let _ = writeln!(s, "(assert (<= X_{i} {}))", num(*hi));
    }
}

/// Write every property into `dir` (replaced as a whole: written beside it, then renamed).
pub fn write(p: &Properties, dir: &Path) -> Result<VnnlibSummary, String> {
    let io = |e: std::io::Error, what: &Path| format!("{}: {e}", what.display());
    if let Some(r) = p.report {
        if r.cubes.len() != p.grid.len() {
            return Err(format!("the report has {} cubes, its grid {}", r.cubes.len(), p.grid.len()));
        }
    }
    let tmp = dir.with_extension("partial");
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(|e| io(e, &tmp))?;
    }
    std::fs::create_dir_all(&tmp).map_err(|e| io(e, &tmp))?;
    let dir_name = dir.file_name().and_then(|n| n.to_str()).unwrap_or("vnnlib").to_string();
    let mut instances = String::new();
    let mut expected = String::from("vnnlib,cube,target,expected\n");
    let (mut files, mut unsat) = (0, 0);
    let mut emit = |name: String, text: String, cube: usize, target: String, claim: &str| -> Result<(), String> {
        let path = tmp.join(&name);
        std::fs::write(&path, text).map_err(|e| io(e, &path))?;
        let _ = writeln!(instances, "policy.onnx,{dir_name}/{name},{TIMEOUT_S}");
        let _ = writeln!(expected, "{dir_name}/{name},{cube},{target},{claim}");
        files += 1;
        if claim == "unsat" {
            unsat += 1;
        }
        Ok(())
    };
    for c in 0..p.grid.len() {
        let bx = p.grid.cube(c);
        let result = p.report.map(|r| &r.cubes[c]);
        match p.space {
            Space::Discrete(n) => {
                for a in 0..*n {
                    // the exact argmax set when the report has one (tighter), else the overlap rule
                    let excluded = result.is_some_and(|r| {
                        let set = if r.argmax_actions.is_empty() { &r.actions } else { &r.argmax_actions };
                        !set.contains(&a)
                    });
                    let claim = if excluded { "unsat" } else { "unknown" };
                    let mut s = String::new();
                    let what = format!(
                        "cube {c}: can action {a} be the argmax? our verification: {}",
                        if excluded { "no (expect unsat)" } else { "not excluded" }
                    );
                    preamble(&mut s, p.title, &what, &bx, p.n_outputs);
                    for b in (0..*n).filter(|b| *b != a) {
                        let _ = writeln!(s, "(assert (>= Y_{a} Y_{b}))");
                    }
                    emit(format!("cube{c:05}_action{a}.vnnlib"), s, c, format!("action {a}"), claim)?;
                }
            }
            Space::Box(_) => {
                let r = result.ok_or("continuous properties state the reported ranges: give a verify.json")?;
                for (k, range) in r.ranges.iter().enumerate() {
                    let lo = range.min - MARGIN_ABS - MARGIN_REL * range.min.abs();
                    let hi = range.max + MARGIN_ABS + MARGIN_REL * range.max.abs();
                    let mut s = String::new();
                    let what = format!(
                        "cube {c}: can output {k} leave [{}, {}] (reported [{}, {}], widened)? expect unsat",
                        num(lo),
                        num(hi),
                        num(range.min),
                        num(range.max)
                    );
                    preamble(&mut s, p.title, &what, &bx, p.n_outputs);
                    let _ = writeln!(s, "(assert (or (and (<= Y_{k} {})) (and (>= Y_{k} {}))))", num(lo), num(hi));
                    emit(format!("cube{c:05}_output{k}.vnnlib"), s, c, format!("output {k}"), "unsat")?;
                }
            }
        }
    }
    write_atomic(&tmp.join("instances.csv"), instances.as_bytes()).map_err(|e| io(e, &tmp))?;
    write_atomic(&tmp.join("expected.csv"), expected.as_bytes()).map_err(|e| io(e, &tmp))?;
    if dir.exists() {
        std::fs::remove_dir_all(dir).map_err(|e| io(e, dir))?;
    }
    std::fs::rename(&tmp, dir).map_err(|e| io(e, dir))?;
    Ok(VnnlibSummary { files, claimed_unsat: unsat })
}
