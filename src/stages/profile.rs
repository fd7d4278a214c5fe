//! The profile stage: a policy's C program built for the ATmega328P (an Arduino Uno) and one
//! decision timed on simavr — cycles, flash and RAM (`DIR/profile.json`). Without avr-gcc or
//! simavr it says what to install and goes on.

use super::StageError;
use crate::export::avr::ProfileOutcome;
use crate::export::{profile_avr, ExportInput};
use crate::progress::Progress;
use std::path::Path;

/// Profile `input`'s C program in `dir`.
pub fn run(input: &ExportInput, dir: &Path, progress: &dyn Progress) -> Result<ProfileOutcome, StageError> {
    progress.begin("avr-gcc, then simavr", None, "programs");
    let outcome = profile_avr(input, dir, 0);
    progress.end();
    Ok(outcome?)
}
