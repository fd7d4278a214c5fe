//! How long work reports how far it got, and learns that it should stop.
//!
//! The library never draws: a stage calls a [`Progress`] it was given. The command line passes
//! one that draws indicatif bars and answers Ctrl-C (`src/cli/progress.rs`); tests and programs
//! that embed the library pass [`Silent`]. Methods take `&self` so that work spread over rayon
//! threads (a grid's hypercubes) can tick one shared bar.

/// Receives the progress of long work.
pub trait Progress: Sync {
    /// A task of `total` units (`None`: unknown) begins; `label` names it ("verify MAGNets"),
    /// `unit` counts it ("steps", "hypercubes").
    fn begin(&self, label: &str, total: Option<u64>, unit: &str);
    /// `done` units of the current task are finished.
    fn set(&self, done: u64);
    /// One more unit of the current task is finished.
    fn tick(&self);
    /// A short status of the current task, e.g. the latest mean return.
    fn status(&self, text: &str);
    /// A line worth keeping, e.g. one finished pipeline stage.
    fn note(&self, line: &str);
    /// The current task is finished.
    fn end(&self);
    /// Whether the user asked the work to stop (Ctrl-C); long loops ask between units.
    fn stop_requested(&self) -> bool {
        false
    }
}

/// Progress that goes nowhere and never asks to stop.
#[derive(Clone, Copy, Debug, Default)]
pub struct Silent;

impl Progress for Silent {
    fn begin(&self, _: &str, _: Option<u64>, _: &str) {}
    fn set(&self, _: u64) {}
    fn tick(&self) {}
    fn status(&self, _: &str) {}
    fn note(&self, _: &str) {}
    fn end(&self) {}
}
