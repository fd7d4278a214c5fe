//! The `magnets` command line: parses, then hands each subcommand to its file in `src/cli/`
//! (each `Args` carries its subcommand's help).

mod cli;

/// mimalloc instead of glibc's malloc: rapier allocates ~25 times a physics step.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "magnets",
    version = concat!(env!("CARGO_PKG_VERSION"), " (commit ", env!("MAGNETS_COMMIT"), ")"),
    about = "From a control task to a small, verified policy: Gymnasium-exact envs, PPO, MAGNets"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List every env with its spaces, time limit and reward threshold.
    Envs(cli::envs::Args),
    #[cfg(feature = "gym")]
    #[command(hide = true)]
    GymWorker(cli::gym_worker::Args),
    Env(cli::env::Args),
    Bench(cli::bench::Args),
    Train(cli::train::Args),
    Eval(cli::eval::Args),
    Predict(cli::predict::Args),
    Verify(cli::verify::Args),
    Reach(cli::reach::Args),
    Pipeline(cli::pipeline::Args),
    Export(cli::export::Args),
    Profile(cli::profile::Args),
    Render(cli::render::Args),
    Distill(cli::distill::Args),
    /// The Markdown renderings of the results files (benches/results/*.json): rewrite or check them.
    Results(cli::results::Args),
    /// Write a finished pipeline run's report.html again: one self-contained page of the run.
    Report(cli::report::Args),
    Baseline(cli::baseline::Args),
    Table2(cli::table::Table2Args),
    /// The paper's Table 7: Layer-M sizes at a fixed MAGNet size on Ant, Hopper and HalfCheetah
    /// (Gymnasium bridge: a build with --features gym), resumable, shardable, with the paper's values.
    Table7(cli::table::SweepArgs),
    /// The paper's Table 8: MAGNet sizes at a fixed Layer-M (Acrobot, LunarLander), resumable,
    /// shardable, with the paper's values.
    Table8(cli::table::SweepArgs),
}

fn main() {
    // A reader that goes away (`| head`) ends the program as it ends any Unix tool, instead of
    // a panic in the next print: Rust ignores SIGPIPE by default. Files are written whole
    // (write, then rename) before anything is printed about them, so nothing is left half-written.
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to its default before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    report_env_failures_as_one_line();
    // Ctrl-C: training loops checkpoint and stop after their current update.
    cli::progress::catch_ctrl_c();
    let result = match Cli::parse().command {
        Command::Envs(a) => cli::envs::run(a),
        #[cfg(feature = "gym")]
        Command::GymWorker(a) => cli::gym_worker::run(a),
        Command::Env(a) => cli::env::run(a),
        Command::Bench(a) => cli::bench::run(a),
        Command::Train(a) => cli::train::run(a),
        Command::Baseline(a) => cli::baseline::run(a),
        Command::Table2(a) => cli::table::run_table2(a),
        Command::Table7(a) => cli::table::run_sweep(magnets::tables::TableKind::Table7, a),
        Command::Table8(a) => cli::table::run_sweep(magnets::tables::TableKind::Table8, a),
        Command::Eval(a) => cli::eval::run(a),
        Command::Predict(a) => cli::predict::run(a),
        Command::Verify(a) => cli::verify::run(a),
        Command::Reach(a) => cli::reach::run(a),
        Command::Pipeline(a) => cli::pipeline::run(a),
        Command::Export(a) => cli::export::run(a),
        Command::Profile(a) => cli::profile::run(a),
        Command::Render(a) => cli::render::run(a),
        Command::Distill(a) => cli::distill::run(a),
        Command::Results(a) => cli::results::run(a),
        Command::Report(a) => cli::report::run(a),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

/// An env that cannot go on (`EnvFailure`: a bridged Gymnasium env whose reset or state
/// failed, or whose worker is gone) is one error line and exit status 1, as every other error,
/// not a panic's report; any other panic goes to the default hook.
fn report_env_failures_as_one_line() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| match info.payload().downcast_ref::<magnets::envs::EnvFailure>() {
        Some(magnets::envs::EnvFailure(e)) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
        None => default(info),
    }));
}
