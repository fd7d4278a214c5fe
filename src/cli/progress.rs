//! The command line's `Progress`: indicatif bars on stderr (hidden when stderr is not a
//! terminal), notes printed above them, and Ctrl-C as a request to stop.

use indicatif::{ProgressBar, ProgressStyle};
use magnets::progress::Progress;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::Duration;

/// Set by Ctrl-C: training loops checkpoint and stop after their current update.
static STOP: AtomicBool = AtomicBool::new(false);

/// Turn Ctrl-C into a stop request (a second Ctrl-C while stopping is ignored).
pub fn catch_ctrl_c() {
    let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst));
}

/// Bars on stderr, one task at a time.
#[derive(Default)]
pub struct Bars {
    bar: Mutex<Option<ProgressBar>>,
}

impl Bars {
    /// No bar yet.
    pub fn new() -> Self {
        Self::default()
    }

    fn with(&self, f: impl FnOnce(&ProgressBar)) {
        if let Some(b) = self.bar.lock().expect("progress lock").as_ref() {
            f(b);
        }
    }
}

impl Progress for Bars {
    fn begin(&self, label: &str, total: Option<u64>, unit: &str) {
        let bar = match total {
            Some(n) => {
                let bar = ProgressBar::new(n);
                let template = format!("{{prefix}} {{bar:30}} {{pos}}/{{len}} {unit}  {{msg}}  [{{elapsed_precise}}]");
                bar.set_style(ProgressStyle::with_template(&template).expect("template"));
                bar
            }
            None => {
                let bar = ProgressBar::new_spinner();
                bar.set_style(ProgressStyle::with_template("{prefix} {spinner} {msg} [{elapsed}]").expect("template"));
                bar.enable_steady_tick(Duration::from_millis(200));
                bar
            }
        };
        bar.set_prefix(label.to_string());
        if let Some(old) = self.bar.lock().expect("progress lock").replace(bar) {
            old.finish_and_clear();
        }
    }

    fn set(&self, done: u64) {
        self.with(|b| b.set_position(done));
    }

    fn tick(&self) {
        self.with(|b| b.inc(1));
    }

    fn status(&self, text: &str) {
        self.with(|b| b.set_message(text.to_string()));
    }

    fn note(&self, line: &str) {
        match self.bar.lock().expect("progress lock").as_ref() {
            Some(b) => b.suspend(|| eprintln!("{line}")),
            None => eprintln!("{line}"),
        }
    }

    fn end(&self) {
        if let Some(b) = self.bar.lock().expect("progress lock").take() {
            b.finish_and_clear();
        }
    }

    fn stop_requested(&self) -> bool {
        STOP.load(Ordering::SeqCst)
    }
}
