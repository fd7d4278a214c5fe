//! `magnets report <RUN_DIR>`: the page of a finished pipeline run, `RUN_DIR/report.html`, made
//! again from what the run wrote (the pipeline writes it at its end).

use anyhow::Result;
use magnets::progress::Silent;
use magnets::stages::report::{self, ReportOptions};
use std::path::PathBuf;

/// Write a finished pipeline run's report.html again from its files.
#[derive(clap::Args)]
pub struct Args {
    /// The run directory, holding its summary.json (e.g. runs/cartpole-s0).
    dir: PathBuf,
}

pub fn run(args: Args) -> Result<()> {
    let r = report::run(&ReportOptions { dir: &args.dir }, &Silent)?;
    for m in &r.missing {
        eprintln!("note: {m} is not in this run; the page says so");
    }
    println!("wrote {} ({} KB, {} images inlined)", r.path.display(), r.bytes / 1024, r.images);
    Ok(())
}
