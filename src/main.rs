//! The `magnets` command line: parses, then hands each subcommand to its file in `src/cli/`.

mod cli;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "magnets",
    version,
    about = "From a control task to a small, verified policy: Gymnasium-exact envs, PPO, MAGNets"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List every env with its spaces, time limit and reward threshold.
    Envs,
    /// Serve one Gymnasium env to a parent magnets process over stdin/stdout (internal).
    #[cfg(feature = "gym")]
    #[command(hide = true)]
    GymWorker(cli::gym_worker::Args),
    /// Drive one env from outside.
    Env(cli::env::Args),
    /// Quick throughput checks.
    Bench(cli::bench::Args),
    /// Train a PPO policy (the original, or with --layer-m the modified one).
    Train(cli::train::Args),
    /// Evaluate a policy file with deterministic actions.
    Eval(cli::eval::Args),
    /// Answer observations read as JSON lines on stdin with {"outputs": [...], "action": ...}.
    Predict(cli::predict::Args),
    /// Output ranges of a policy over its env's grid, of a network over one box, or join slices.
    Verify(cli::verify::Args),
    /// Train, distil, evaluate, verify and export one env end to end.
    Pipeline(cli::pipeline::Args),
    /// Write a policy as programs (Python, C, Rust) and for verification tools (ONNX, NNet, VNN-LIB).
    Export(cli::export::Args),
    /// Build a policy's C program for an Arduino Uno and time one decision on simavr.
    Profile(cli::profile::Args),
    /// Render episodes headless to PNG frames and a GIF.
    Render(cli::render::Args),
    /// Distil a modified policy (trained with --layer-m) into MAGNets.
    Distill(cli::distill::Args),
}

fn main() {
    // Ctrl-C: training loops checkpoint and stop after their current update.
    cli::progress::catch_ctrl_c();
    let result = match Cli::parse().command {
        Command::Envs => cli::envs::run(),
        #[cfg(feature = "gym")]
        Command::GymWorker(a) => cli::gym_worker::run(a),
        Command::Env(a) => cli::env::run(a),
        Command::Bench(a) => cli::bench::run(a),
        Command::Train(a) => cli::train::run(a),
        Command::Eval(a) => cli::eval::run(a),
        Command::Predict(a) => cli::predict::run(a),
        Command::Verify(a) => cli::verify::run(a),
        Command::Pipeline(a) => cli::pipeline::run(a),
        Command::Export(a) => cli::export::run(a),
        Command::Profile(a) => cli::profile::run(a),
        Command::Render(a) => cli::render::run(a),
        Command::Distill(a) => cli::distill::run(a),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
