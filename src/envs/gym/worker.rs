//! The worker side of [`super::RemoteEnv`]s: `count` in-process Gymnasium envs of one id served
//! over a binary protocol on stdin/stdout (`magnets gym-worker REQUEST`).
//!
//! The worker first writes one JSON line, `{"spec": .., "state_layout": ".."}` or
//! `{"error": ".."}`; then it answers requests, in order, until its input ends. Every request is
//! an op byte, the u32 index of the env it is for, and the op's bytes. Replies are written out
//! when no further request is waiting, so that a batch of requests gets one batch of replies.
//! Numbers are little-endian.
//!
//! | request | bytes after op and index | reply after status 0 |
//! |---|---|---|
//! | `r` reset | u8 has_seed, u64 seed | obs |
//! | `d` discrete step | u8 autoreset, i64 action | obs, f64 reward, u8 terminated, u8 truncated[, obs] |
//! | `c` continuous step | u8 autoreset, u32 n, n × f32 | as `d` |
//! | `g` get state | | u32 n, n × f64 |
//! | `s` set state | u32 n, n × f64 | obs |
//!
//! `obs` is `obs_dim` f32s. A step with autoreset that ends its episode resets the env at once
//! (continuing its seed stream) and appends the new episode's first observation, which saves
//! the round trip a separate reset would cost. Status 1 is followed by u32 length and a UTF-8
//! error message.

use super::{GymRequest, PyGymEnv};
use crate::envs::{Action, Env, EnvFailure, EnvSpec};
use serde::{Deserialize, Serialize};
use std::io::{self, BufReader, Read, Write};

pub(super) const RESET: u8 = b'r';
pub(super) const STEP_DISCRETE: u8 = b'd';
pub(super) const STEP_CONTINUOUS: u8 = b'c';
pub(super) const GET_STATE: u8 = b'g';
pub(super) const SET_STATE: u8 = b's';
pub(super) const OK: u8 = 0;
pub(super) const FAILED: u8 = 1;

/// What a worker is started with: the env, and how many of it to host.
#[derive(Serialize, Deserialize)]
pub(super) struct WorkerRequest {
    pub env: GymRequest,
    pub count: usize,
}

/// The worker's first line.
#[derive(Serialize, Deserialize)]
#[serde(untagged)]
pub(super) enum Hello {
    Ready { spec: EnvSpec, state_layout: String },
    Failed { error: String },
}

pub(super) fn read_u8(r: &mut impl Read) -> io::Result<u8> {
    let mut b = [0u8; 1];
    r.read_exact(&mut b)?;
    Ok(b[0])
}
pub(super) fn read_u32(r: &mut impl Read) -> io::Result<u32> {
    let mut b = [0u8; 4];
    r.read_exact(&mut b)?;
    Ok(u32::from_le_bytes(b))
}
pub(super) fn read_u64(r: &mut impl Read) -> io::Result<u64> {
    let mut b = [0u8; 8];
    r.read_exact(&mut b)?;
    Ok(u64::from_le_bytes(b))
}
pub(super) fn read_f32(r: &mut impl Read) -> io::Result<f32> {
    let mut b = [0u8; 4];
    r.read_exact(&mut b)?;
    Ok(f32::from_le_bytes(b))
}
pub(super) fn read_f64(r: &mut impl Read) -> io::Result<f64> {
    Ok(f64::from_bits(read_u64(r)?))
}
pub(super) fn read_message(r: &mut impl Read) -> io::Result<String> {
    let n = read_u32(r)? as usize;
    let mut b = vec![0u8; n];
    r.read_exact(&mut b)?;
    Ok(String::from_utf8_lossy(&b).into_owned())
}
pub(super) fn write_message(w: &mut impl Write, msg: &str) -> io::Result<()> {
    w.write_all(&[FAILED])?;
    w.write_all(&(msg.len() as u32).to_le_bytes())?;
    w.write_all(msg.as_bytes())
}

/// The worker's protocol channel: this process's stdout, moved to a descriptor of its own, with
/// file descriptor 1 pointed at stderr, so that whatever a Python env or MuJoCo prints goes to
/// the terminal instead of into the parent's pipe.
pub fn protocol_stdout() -> io::Result<std::fs::File> {
    use pyo3::prelude::*;
    use std::os::fd::FromRawFd;
    let fd: i32 = Python::attach(|py| -> PyResult<i32> {
        let os = py.import("os")?;
        let sys = py.import("sys")?;
        sys.getattr("stdout")?.call_method0("flush")?;
        let fd: i32 = os.call_method1("dup", (1,))?.extract()?;
        os.call_method1("dup2", (2, 1))?;
        Ok(fd)
    })
    .map_err(|e| io::Error::other(format!("moving the worker's stdout aside: {e}")))?;
    // SAFETY: `fd` was just made by dup(2) and nothing else owns or closes it
    Ok(unsafe { std::fs::File::from_raw_fd(fd) })
}

/// Run `f`, turning a panic (an `EnvFailure`: the Env trait's way to fail in `reset` and
/// `state`) into its message.
fn caught<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).map_err(|p| {
        p.downcast_ref::<EnvFailure>()
            .map(|EnvFailure(e)| e.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default()
    })
}

/// The worker's envs, made as `request` asks; the first line (ready or failed) is written.
fn make_envs(request: &str, output: &mut impl Write) -> io::Result<Option<Vec<PyGymEnv>>> {
    let made = serde_json::from_str::<WorkerRequest>(request)
        .map_err(|e| format!("bad worker request {request}: {e}"))
        .and_then(|r| (0..r.count.max(1)).map(|_| PyGymEnv::new(&r.env)).collect::<Result<Vec<_>, _>>());
    let (hello, envs) = match made {
        Ok(envs) => {
            let hello = Hello::Ready { spec: envs[0].spec().clone(), state_layout: envs[0].state_layout().to_string() };
            (hello, Some(envs))
        }
        Err(error) => (Hello::Failed { error }, None),
    };
    serde_json::to_writer(&mut *output, &hello)?;
    output.write_all(b"\n")?;
    output.flush()?;
    Ok(envs)
}

/// The buffers requests are read into.
struct Scratch {
    obs: Vec<f32>,
    action: Vec<f32>,
    state: Vec<f64>,
}

fn write_obs(w: &mut impl Write, obs: &[f32]) -> io::Result<()> {
    w.write_all(&[OK])?;
    obs.iter().try_for_each(|x| w.write_all(&x.to_le_bytes()))
}

/// Serve the envs that `request` (JSON of a [`WorkerRequest`]) names until `input` ends.
pub fn serve_worker(request: &str, input: impl Read, mut output: impl Write) -> io::Result<()> {
    // its own buffer, whose emptiness says that no request is waiting
    let mut input = BufReader::with_capacity(1 << 16, input);
    let Some(mut envs) = make_envs(request, &mut output)? else { return Ok(()) };
    // a quiet panic: the message goes back to the parent, which reports it
    std::panic::set_hook(Box::new(|_| {}));
    let mut scratch = Scratch { obs: vec![0f32; envs[0].spec().obs_dim()], action: Vec::new(), state: Vec::new() };
    loop {
        let op = match read_u8(&mut input) {
            Ok(op) => op,
            Err(e) if e.kind() == io::ErrorKind::UnexpectedEof => return Ok(()),
            Err(e) => return Err(e),
        };
        let index = read_u32(&mut input)? as usize;
        let n_envs = envs.len();
        let env = envs.get_mut(index).ok_or_else(|| {
            io::Error::new(io::ErrorKind::InvalidData, format!("env index {index} of a worker with {n_envs}"))
        })?;
        answer(op, env, &mut input, &mut output, &mut scratch)?;
        // answer a batch at once: write out only when no further request is waiting
        if input.buffer().is_empty() {
            output.flush()?;
        }
    }
}

/// Read the rest of request `op` for `env` and write its reply.
fn answer(
    op: u8,
    env: &mut PyGymEnv,
    input: &mut impl Read,
    output: &mut impl Write,
    s: &mut Scratch,
) -> io::Result<()> {
    match op {
        RESET => {
            let has_seed = read_u8(input)? != 0;
            let seed = read_u64(input)?;
            match caught(|| env.reset_into(has_seed.then_some(seed), &mut s.obs)) {
                Ok(()) => write_obs(output, &s.obs),
                Err(msg) => write_message(output, &msg),
            }
        }
        STEP_DISCRETE | STEP_CONTINUOUS => step(op, env, input, output, s),
        GET_STATE => match caught(|| env.state()) {
            Ok(state) => {
                output.write_all(&[OK])?;
                output.write_all(&(state.len() as u32).to_le_bytes())?;
                state.iter().try_for_each(|x| output.write_all(&x.to_le_bytes()))
            }
            Err(msg) => write_message(output, &msg),
        },
        SET_STATE => {
            let n = read_u32(input)? as usize;
            s.state.clear();
            for _ in 0..n {
                s.state.push(read_f64(input)?);
            }
            match env.set_state_into(&s.state, &mut s.obs) {
                Ok(()) => write_obs(output, &s.obs),
                Err(e) => write_message(output, &e.to_string()),
            }
        }
        other => Err(io::Error::new(io::ErrorKind::InvalidData, format!("unknown worker request {other}"))),
    }
}

/// A step request (discrete or continuous), with the reset of autoreset appended.
fn step(op: u8, env: &mut PyGymEnv, input: &mut impl Read, output: &mut impl Write, s: &mut Scratch) -> io::Result<()> {
    let autoreset = read_u8(input)? != 0;
    let result = if op == STEP_DISCRETE {
        let a = read_u64(input)? as i64;
        env.step_into(Action::Discrete(a), &mut s.obs)
    } else {
        let n = read_u32(input)? as usize;
        s.action.clear();
        for _ in 0..n {
            s.action.push(read_f32(input)?);
        }
        env.step_into(Action::Continuous(&s.action), &mut s.obs)
    };
    let out = match result {
        Ok(out) => out,
        Err(e) => return write_message(output, &e.to_string()),
    };
    write_obs(output, &s.obs)?;
    output.write_all(&out.reward.to_le_bytes())?;
    output.write_all(&[out.terminated as u8, out.truncated as u8])?;
    if autoreset && (out.terminated || out.truncated) {
        // a failed reset cannot be answered in this reply; the env then stays over and the
        // parent's next step reports the episode as over
        if caught(|| env.reset_into(None, &mut s.obs)).is_err() {
            return Err(io::Error::other("reset after an episode's end failed"));
        }
        s.obs.iter().try_for_each(|x| output.write_all(&x.to_le_bytes()))?;
    }
    Ok(())
}
