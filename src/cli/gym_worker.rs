//! `magnets gym-worker REQUEST` (hidden): host bridged Gymnasium envs for a parent magnets
//! process over stdin/stdout.

use anyhow::{Context, Result};
use std::io::BufWriter;

/// Serve one Gymnasium env to a parent magnets process over stdin/stdout (internal: each
/// bridged env runs in a worker of its own).
#[derive(clap::Args)]
pub struct Args {
    /// The env request, JSON.
    request: String,
}

/// Serve until the parent closes the pipe.
pub fn run(args: Args) -> Result<()> {
    let stdin = std::io::stdin().lock();
    let stdout = BufWriter::new(magnets::envs::gym::protocol_stdout().context("gym-worker")?);
    magnets::envs::gym::serve_worker(&args.request, stdin, stdout).context("gym-worker: I/O error")
}
