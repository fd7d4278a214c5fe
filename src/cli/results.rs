//! `magnets results render [--check]`: the Markdown renderings of `benches/results/*.json` (each
//! `NAME.md`, and the tables README.md and docs/ quote between `<!-- results ... -->` markers)
//! rewritten from the files, or checked to be current.

use anyhow::{bail, Result};
use magnets::results;
use std::path::PathBuf;

/// The results files' renderings: rewrite them, or check that they are current.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Subcommand)]
enum Command {
    /// Rewrite every stale rendering of `benches/results/*.json`: its `NAME.md`, and the tables
    /// README.md and docs/**/*.md quote (`<!-- results FILE#TABLE [columns=K,..] [where=K:V] -->`
    /// ... `<!-- /results -->`); with `--check`, write nothing and fail naming each stale one.
    Render {
        /// Fail (exit 1) naming every stale rendering instead of rewriting it.
        #[arg(long)]
        check: bool,
        /// The repository root.
        #[arg(long, default_value = ".")]
        root: PathBuf,
    },
}

pub fn run(args: Args) -> Result<()> {
    let Command::Render { check, root } = args.command;
    if check {
        let stale = results::check(&root)?;
        for s in &stale {
            eprintln!("stale: {s}");
        }
        if !stale.is_empty() {
            bail!("{} stale rendering(s); `magnets results render` rewrites them", stale.len());
        }
        println!("every rendering of {} is current", results::tree::RESULTS_DIR);
    } else {
        let written = results::refresh(&root)?;
        for w in &written {
            println!("wrote {w}");
        }
        println!("{} file(s) rewritten; every rendering of {} is current", written.len(), results::tree::RESULTS_DIR);
    }
    Ok(())
}
