//! `magnets env serve <ENV>`: drive one env over JSON lines on stdin and stdout.

use anyhow::{Context, Result};
use clap::Subcommand;
use std::io::BufWriter;

/// Drive one env from outside.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Serve an env over JSON lines on stdin/stdout.
    ///
    /// Requests: {"reset": {"seed": 3}}, {"reset": {"state": [...]}}, {"step": 1} or
    /// {"step": [0.3]}, {"spec": null}. Each gets one JSON line back; a bad line gets
    /// {"error": "..."} and serving goes on. End of input ends the process with status 0.
    Serve {
        /// Env id or alias, e.g. cartpole or CartPole-v1.
        env: String,
    },
}

/// Serve until standard input ends.
pub fn run(args: Args) -> Result<()> {
    let Command::Serve { env } = args.command;
    let mut e = magnets::envs::make(&env)?;
    let stdin = std::io::stdin().lock();
    let stdout = BufWriter::new(std::io::stdout().lock());
    magnets::envs::serve::serve(e.as_mut(), stdin, stdout).context("env serve: I/O error")
}
