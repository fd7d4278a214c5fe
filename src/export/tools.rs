//! Running external tools (compilers, simulators) with a time limit and a clear error.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Whether `name` runs from PATH.
pub fn have_tool(name: &str) -> bool {
    Command::new(name).arg("--version").stdout(Stdio::null()).stderr(Stdio::null()).status().is_ok()
}

/// Run `program args` in `dir`; its stdout and stderr together, or an error naming the
/// command and what it printed (non-zero exit, or killed after `timeout_s`).
pub fn run_tool(program: &str, args: &[&str], dir: &Path, timeout_s: u64) -> Result<String, String> {
    let cmd_line = format!("{program} {}", args.join(" "));
    let mut child = Command::new(program)
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("{cmd_line}: cannot start: {e}"))?;
    let (mut out, mut err) = (child.stdout.take().expect("piped"), child.stderr.take().expect("piped"));
    let reader = std::thread::spawn(move || {
        use std::io::Read;
        let mut o = String::new();
        let _ = out.read_to_string(&mut o);
        o
    });
    let err_reader = std::thread::spawn(move || {
        use std::io::Read;
        let mut e = String::new();
        let _ = err.read_to_string(&mut e);
        e
    });
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().map_err(|e| format!("{cmd_line}: {e}"))? {
            break s;
        }
        if start.elapsed() > Duration::from_secs(timeout_s) {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("{cmd_line}: still running after {timeout_s} s; killed"));
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let text = reader.join().unwrap_or_default() + &err_reader.join().unwrap_or_default();
    if status.success() {
        Ok(text)
    } else {
        Err(format!("{cmd_line} (in {}) failed with {status}:\n{text}", dir.display()))
    }
}
