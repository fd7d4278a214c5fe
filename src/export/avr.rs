//! The edge profile: the C policy built for the Arduino Uno's ATmega328P with `avr-gcc`, run on
//! the `simavr` simulator, with the cycles of one decision (Timer1 at the CPU clock, extended by
//! its overflow interrupt), the flash and RAM it takes, and its outputs checked against the IR.
//!
//! Needs `avr-gcc`, `avr-size` and `simavr` on PATH (Debian: `apt-get install gcc-avr avr-libc
//! simavr`); without them `profile` answers `Skipped` with that line.

use super::program::{ActionRule, Program};
use super::tools::{have_tool, run_tool};
use std::fmt::Write;
use std::path::Path;

/// The MCU and clock of an Arduino Uno.
pub const MCU: &str = "atmega328p";
pub const F_CPU: u64 = 16_000_000;
/// ATmega328P flash, and what the Uno's bootloader leaves of it.
pub const FLASH_BYTES: usize = 32 * 1024;
pub const UNO_FLASH_BYTES: usize = 32 * 1024 - 512;
/// ATmega328P SRAM.
pub const RAM_BYTES: usize = 2048;

/// What one profile measured.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct AvrProfile {
    pub mcu: String,
    pub f_cpu_hz: u64,
    /// `.text + .data` of the compiled policy alone (`avr-gcc -Os`).
    pub policy_flash_bytes: usize,
    /// `.data + .bss` of the policy alone.
    pub policy_static_ram_bytes: usize,
    /// Stack of one decision (`magnets_act` + `magnets_outputs`, from `-fstack-usage`).
    pub policy_stack_bytes: usize,
    /// The linked firmware (policy + measuring harness with its test states), when it links.
    pub firmware_flash_bytes: Option<usize>,
    pub firmware_ram_bytes: Option<usize>,
    /// Whether the policy fits an Uno: flash beside the bootloader, static RAM + stack in SRAM.
    pub fits_uno: bool,
    /// States the decision was timed on.
    pub states: usize,
    /// Cycles of one `magnets_act` call (timer read overhead subtracted), over the states.
    pub cycles_mean: Option<f64>,
    pub cycles_min: Option<u64>,
    pub cycles_max: Option<u64>,
    /// `cycles_mean` at 16 MHz.
    pub microseconds_mean: Option<f64>,
    /// Largest |AVR output − IR output| over the states.
    pub max_abs_error: Option<f64>,
    /// States where the AVR build chose the IR's action.
    pub actions_agree: Option<usize>,
    /// Why a number is missing (does not fit, did not link).
    pub note: Option<String>,
}

/// A profile, or the line that says why there is none.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ProfileOutcome {
    Profiled(AvrProfile),
    Skipped(String),
}

/// Whether the AVR tools are installed; `Err` is the line to print when not.
pub fn tools_present() -> Result<(), String> {
    for t in ["avr-gcc", "avr-size", "simavr"] {
        if !have_tool(t) {
            return Err(format!(
                "AVR profile skipped: {t} not found (Debian: apt-get install gcc-avr avr-libc simavr)"
            ));
        }
    }
    Ok(())
}

fn hex_literal(v: f32) -> String {
    format!("0x{:08x}UL", v.to_bits())
}

/// The measuring harness: times `magnets_act` on each state and prints, per state,
/// `S <i> c=<cycles> a=<action> o=<hex outputs>` over the UART, then sleeps with interrupts off
/// (which ends simavr).
fn harness(p: &Program, states: &[Vec<f32>]) -> String {
    let dim = p.inputs.len();
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"/* Measuring harness written by magnets: cycles of one decision on {MCU}. */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/pgmspace.h>
#include <avr/sleep.h>
#include <stdint.h>
#include <string.h>
#include "policy.h"

#define N_STATES {n}
/* the states as float bit patterns, in flash */
static const uint32_t STATES[N_STATES][{dim}] PROGMEM = {{"#,
        n = states.len()
    );
    for st in states {
        let v: Vec<String> = st.iter().map(|x| hex_literal(*x)).collect();
        let _ = writeln!(s, "    {{{}}},", v.join(", "));
    }
    let act = match p.action {
        ActionRule::Argmax => "action = magnets_act(state);",
        ActionRule::Clip { .. } => "magnets_act(state, clipped);",
    };
    s.push_str("};");
    s.push_str(&HARNESS_RUNTIME.replace("@ACTION@", act));
    s.push('\n');
    s
}

/// The harness after its table of states: a cycle counter on timer 1, a UART writer, and
/// `main`, which times `@ACTION@` (one decision) on every state and prints the cycles, the
/// action and the outputs' bit patterns.
const HARNESS_RUNTIME: &str = r#"

static volatile uint16_t overflows;
ISR(TIMER1_OVF_vect) { overflows++; }

static uint32_t cycles_now(void) {
    uint8_t sreg = SREG;
    cli();
    uint16_t t = TCNT1;
    uint32_t o = overflows;
    if ((TIFR1 & _BV(TOV1)) && t < 0x8000) o++;
    SREG = sreg;
    return (o << 16) | t;
}

static void put(char c) {
    while (!(UCSR0A & _BV(UDRE0))) {}
    UDR0 = c;
}
static void put_str(const char *s) { while (*s) put(*s++); }
static void put_u32(uint32_t v) {
    char b[10];
    int n = 0;
    do { b[n++] = (char)('0' + v % 10); v /= 10; } while (v);
    while (n) put(b[--n]);
}
static void put_hex(uint32_t v) {
    for (int k = 7; k >= 0; k--) put("0123456789abcdef"[(v >> (4 * k)) & 15]);
}

int main(void) {
    UBRR0 = 8;
    UCSR0B = _BV(TXEN0);
    UCSR0C = _BV(UCSZ01) | _BV(UCSZ00);
    TCCR1A = 0;
    TIMSK1 = _BV(TOIE1);
    sei();
    TCNT1 = 0;
    TCCR1B = _BV(CS10);
    uint32_t t0 = cycles_now();
    uint32_t overhead = cycles_now() - t0;
    for (uint16_t i = 0; i < N_STATES; i++) {
        float state[MAGNETS_STATE_DIM], out[MAGNETS_OUTPUT_DIM], clipped[MAGNETS_OUTPUT_DIM];
        int action = -1;
        memcpy_P(state, STATES[i], sizeof state);
        (void)clipped;
        uint32_t a = cycles_now();
        @ACTION@
        uint32_t b = cycles_now();
        magnets_outputs(state, out);
        put_str("S ");
        put_u32(i);
        put_str(" c=");
        put_u32(b - a - overhead);
        put_str(" a=");
        if (action < 0) put('-'); else put_u32((uint32_t)action);
        put_str(" o=");
        for (int k = 0; k < MAGNETS_OUTPUT_DIM; k++) {
            uint32_t bits;
            memcpy(&bits, &out[k], 4);
            if (k) put(',');
            put_hex(bits);
        }
        put('\n');
    }
    put_str("done\n");
    cli();
    sleep_enable();
    sleep_cpu();
    return 0;
}"#;

/// `text`, `data`, `bss` of an object or ELF (`avr-size`, Berkeley format); `file` is relative to `dir`.
fn sizes(file: &Path, dir: &Path) -> Result<(usize, usize, usize), String> {
    let out = run_tool("avr-size", &[file.to_str().expect("utf-8 path")], dir, 60)?;
    let line = out.lines().nth(1).ok_or_else(|| format!("avr-size printed no sizes: {out}"))?;
    let v: Vec<usize> = line.split_whitespace().take(3).filter_map(|t| t.parse().ok()).collect();
    match v[..] {
        [t, d, b] => Ok((t, d, b)),
        _ => Err(format!("cannot read avr-size output: {line}")),
    }
}

/// Stack bytes of the two policy functions from gcc's `.su` file.
fn stack_bytes(su: &Path) -> usize {
    let text = std::fs::read_to_string(su).unwrap_or_default();
    text.lines()
        .filter(|l| l.contains(":magnets_act\t") || l.contains(":magnets_outputs\t"))
        .filter_map(|l| l.split('\t').nth(1)?.trim().parse::<usize>().ok())
        .sum()
}

/// One line of the harness's output.
struct Decision {
    cycles: u64,
    action: Option<usize>,
    outputs: Vec<f32>,
}

fn parse_decisions(text: &str) -> Vec<Decision> {
    let plain: String = {
        // drop ANSI colour escapes that simavr wraps UART lines in
        let mut s = String::new();
        let mut esc = false;
        for ch in text.chars() {
            match (esc, ch) {
                (false, '\u{1b}') => esc = true,
                (true, 'm') => esc = false,
                (true, _) => {}
                (false, c) => s.push(c),
            }
        }
        s
    };
    plain
        .lines()
        .filter_map(|l| {
            let l = l.trim().trim_end_matches('.');
            let mut it = l.strip_prefix("S ")?.split_whitespace().skip(1);
            let cycles = it.next()?.strip_prefix("c=")?.parse().ok()?;
            let a = it.next()?.strip_prefix("a=")?;
            let action = a.parse().ok();
            let outputs = it
                .next()?
                .strip_prefix("o=")?
                .split(',')
                .map(|h| u32::from_str_radix(h, 16).ok().map(f32::from_bits))
                .collect::<Option<Vec<_>>>()?;
            Some(Decision { cycles, action, outputs })
        })
        .collect()
}

/// Build `policy.c` (already in `dir` with `policy.h`) for the ATmega328P, run it on simavr on
/// `states`, and compare with `reference` (the IR's outputs and action per state).
pub fn profile(
    p: &Program,
    dir: &Path,
    states: &[Vec<f32>],
    reference: &[(Vec<f32>, Option<usize>)],
) -> Result<ProfileOutcome, String> {
    if let Err(line) = tools_present() {
        return Ok(ProfileOutcome::Skipped(line));
    }
    let cflags = ["-mmcu=atmega328p", "-DF_CPU=16000000UL", "-Os", "-std=c99", "-Wall"];
    let mut args: Vec<&str> = cflags.to_vec();
    args.extend(["-fstack-usage", "-c", "policy.c", "-o", "policy.o"]);
    run_tool("avr-gcc", &args, dir, 600)?;
    let (text, data, bss) = sizes(Path::new("policy.o"), dir)?;
    let stack = stack_bytes(&dir.join("policy.su"));
    let mut prof = AvrProfile {
        mcu: MCU.into(),
        f_cpu_hz: F_CPU,
        policy_flash_bytes: text + data,
        policy_static_ram_bytes: data + bss,
        policy_stack_bytes: stack,
        firmware_flash_bytes: None,
        firmware_ram_bytes: None,
        fits_uno: text + data <= UNO_FLASH_BYTES && data + bss + stack <= RAM_BYTES,
        states: 0,
        cycles_mean: None,
        cycles_min: None,
        cycles_max: None,
        microseconds_mean: None,
        max_abs_error: None,
        actions_agree: None,
        note: None,
    };
    std::fs::write(dir.join("harness.c"), harness(p, states)).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut link: Vec<&str> = cflags.to_vec();
    link.extend(["harness.c", "policy.o", "-o", "firmware.elf"]);
    if let Err(e) = run_tool("avr-gcc", &link, dir, 600) {
        prof.note = Some(format!(
            "does not link for the {MCU} ({} bytes of flash for the policy alone, {} available): {}",
            text + data,
            FLASH_BYTES,
            e.lines()
                .filter(|l| l.contains("overflowed"))
                .find_map(|l| l.find("region").map(|i| &l[i..]))
                .unwrap_or("link failed")
                .trim()
        ));
        prof.fits_uno = false;
        return Ok(ProfileOutcome::Profiled(prof));
    }
    let (ft, fd, fb) = sizes(Path::new("firmware.elf"), dir)?;
    prof.firmware_flash_bytes = Some(ft + fd);
    prof.firmware_ram_bytes = Some(fd + fb);
    let out = run_tool("simavr", &["-m", MCU, "-f", "16000000", "firmware.elf"], dir, 600)?;
    let ds = parse_decisions(&out);
    if ds.len() != states.len() {
        return Err(format!("simavr printed {} of {} decisions:\n{out}", ds.len(), states.len()));
    }
    let cycles: Vec<u64> = ds.iter().map(|d| d.cycles).collect();
    let mean = cycles.iter().sum::<u64>() as f64 / cycles.len() as f64;
    prof.states = ds.len();
    prof.cycles_mean = Some(mean);
    prof.cycles_min = cycles.iter().min().copied();
    prof.cycles_max = cycles.iter().max().copied();
    prof.microseconds_mean = Some(mean / (F_CPU as f64 / 1e6));
    let mut err = 0.0f64;
    let mut agree = 0;
    for (d, (out, act)) in ds.iter().zip(reference) {
        for (a, b) in d.outputs.iter().zip(out) {
            err = err.max((*a as f64 - *b as f64).abs());
        }
        if d.action == *act {
            agree += 1;
        }
    }
    prof.max_abs_error = Some(err);
    prof.actions_agree = Some(agree);
    Ok(ProfileOutcome::Profiled(prof))
}

/// A few lines that say what a profile measured.
pub fn describe(p: &AvrProfile) -> String {
    let mut s = format!(
        "{} at {} MHz: policy {} B flash, {} B static RAM, {} B stack; {}",
        p.mcu,
        p.f_cpu_hz / 1_000_000,
        p.policy_flash_bytes,
        p.policy_static_ram_bytes,
        p.policy_stack_bytes,
        if p.fits_uno { "fits an Arduino Uno" } else { "does NOT fit an Arduino Uno (32256 B flash, 2048 B RAM)" }
    );
    if let (Some(f), Some(r)) = (p.firmware_flash_bytes, p.firmware_ram_bytes) {
        s += &format!("\nfirmware with the timing harness: {f} B flash, {r} B static RAM");
    }
    if let (Some(m), Some(lo), Some(hi), Some(us)) = (p.cycles_mean, p.cycles_min, p.cycles_max, p.microseconds_mean) {
        s += &format!("\none decision: {m:.0} cycles on average ({lo}..{hi} over {} states) = {us:.1} µs", p.states);
    }
    if let (Some(e), Some(a)) = (p.max_abs_error, p.actions_agree) {
        s += &format!("\nAVR outputs vs the IR: max |difference| {e:.2e}; same action on {a} of {} states", p.states);
    }
    if let Some(n) = &p.note {
        s += &format!("\n{n}");
    }
    s
}
