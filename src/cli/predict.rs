//! `magnets predict --policy FILE`: observations in as JSON lines, outputs and actions out.

use anyhow::{Context, Result};
use magnets::policy::{ActionOut, PolicyFile};
use serde_json::{json, Value};
use std::io::{BufRead, BufWriter, Write};
use std::path::PathBuf;

/// Answer observations read as JSON lines on stdin with {"outputs": [...], "action": ...}.
#[derive(clap::Args)]
pub struct Args {
    /// Policy JSON file, or (with --env) any network file: ONNX (.onnx, .onnx.gz), NNet, a
    /// network JSON.
    #[arg(long)]
    policy: PathBuf,
    /// The env the policy acts in (id or alias): needed for a bare network, whose file does not
    /// say its action space; checked against a policy file's own.
    #[arg(long)]
    env: Option<String>,
}

/// Answer every line; a bad line gets {"error": ...} and the next one is read.
pub fn run(args: Args) -> Result<()> {
    let policy = match &args.env {
        Some(env) => PolicyFile::load_for(&args.policy, env)?.0,
        None => PolicyFile::load(&args.policy).map_err(|e| {
            anyhow::anyhow!("{e} (a bare network file such as ONNX needs --env ENV to know its actions)")
        })?,
    };
    let mut runner = policy.runner();
    let dim = policy.in_dim();
    let mut out = BufWriter::new(std::io::stdout().lock());
    for (n, line) in std::io::stdin().lock().lines().enumerate() {
        let line = line.context("reading stdin")?;
        if line.trim().is_empty() {
            continue;
        }
        let reply: Value = match serde_json::from_str::<Vec<f32>>(&line) {
            Ok(obs) if obs.len() == dim && obs.iter().all(|v| v.is_finite()) => {
                let outputs = runner.outputs(&obs).to_vec();
                let action = match runner.act(&obs) {
                    ActionOut::Discrete(a) => json!(a),
                    ActionOut::Continuous(a) => json!(a),
                };
                json!({"outputs": outputs, "action": action})
            }
            Ok(obs) => json!({"error": format!("line {}: expected {dim} finite numbers, got {}", n + 1, obs.len())}),
            Err(e) => json!({"error": format!("line {}: not a JSON array of numbers: {e}", n + 1)}),
        };
        writeln!(out, "{reply}")?;
        out.flush()?;
    }
    Ok(())
}
