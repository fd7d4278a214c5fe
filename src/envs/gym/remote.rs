//! `RemoteEnv`: a Gymnasium env in a worker process, driven over a pipe.
//!
//! The worker is this program started again as `magnets gym-worker REQUEST` (found as
//! `MAGNETS_EXE`, the running executable when it is `magnets`, or the `magnets` next to the
//! running executable or one directory up, where cargo puts it beside test binaries).
//!
//! A group of N envs (a `VecEnv`'s) shares one worker per core, each hosting its share of the
//! envs: a wake-up of another process costs tens of microseconds (more than a small MuJoCo
//! step), so a worker gets its whole batch of requests in one write and answers it in one.
//! `VecEnv` drives them split-phase ([`Pipelined`]): every request is buffered, then every
//! worker flushed, then the answers read in order. No allocation per step on this side.

use super::worker::{
    read_f32, read_f64, read_message, read_u32, read_u8, Hello, WorkerRequest, GET_STATE, OK, RESET, SET_STATE,
    STEP_CONTINUOUS, STEP_DISCRETE,
};
use super::GymRequest;
use crate::envs::time_limit::EpisodeGuard;
use crate::envs::{Action, Env, EnvError, EnvFailure, EnvSpec, Pipelined, StepOutcome};
use std::io::{self, BufRead, BufReader, BufWriter, Write};
use std::path::PathBuf;
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::sync::{Arc, Mutex, MutexGuard};

/// The `magnets` executable that runs workers.
fn worker_exe() -> Result<PathBuf, String> {
    if let Some(p) = std::env::var_os("MAGNETS_EXE") {
        return Ok(PathBuf::from(p));
    }
    let exe = std::env::current_exe().map_err(|e| format!("cannot locate the running executable: {e}"))?;
    let name = format!("magnets{}", std::env::consts::EXE_SUFFIX);
    if exe.file_name().is_some_and(|n| n == name.as_str()) {
        return Ok(exe);
    }
    let dir = exe.parent().map(PathBuf::from).unwrap_or_default();
    [dir.join(&name), dir.join("..").join(&name)].into_iter().find(|p| p.is_file()).ok_or_else(|| {
        format!(
            "cannot find the magnets executable that runs Gymnasium workers (looked beside {}); set MAGNETS_EXE",
            exe.display()
        )
    })
}

/// One worker process and its pipes.
struct Worker {
    child: Child,
    to: BufWriter<ChildStdin>,
    from: BufReader<ChildStdout>,
    exe: PathBuf,
}

impl Drop for Worker {
    fn drop(&mut self) {
        // the worker holds nothing worth saving; do not wait on a Python that may be busy
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Worker {
    /// Start a worker hosting `count` envs of `request`; it describes them when it is ready (`greet`).
    fn spawn(request: &GymRequest, count: usize) -> Result<Worker, String> {
        let exe = worker_exe()?;
        let json = serde_json::to_string(&WorkerRequest { env: request.clone(), count }).expect("request serializes");
        let mut child = Command::new(&exe)
            .arg("gym-worker")
            .arg(&json)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| format!("cannot start the Gymnasium worker {}: {e}", exe.display()))?;
        let to = BufWriter::new(child.stdin.take().expect("piped stdin"));
        let from = BufReader::new(child.stdout.take().expect("piped stdout"));
        Ok(Worker { child, to, from, exe })
    }

    /// Read the worker's hello line: its envs' spec and state layout, or why it has none.
    fn greet(&mut self) -> Result<(EnvSpec, String), String> {
        let mut line = String::new();
        match self.from.read_line(&mut line) {
            Ok(0) | Err(_) => Err(format!(
                "the Gymnasium worker ({} gym-worker) exited before it described the env; its error is above",
                self.exe.display()
            )),
            Ok(_) => match serde_json::from_str::<Hello>(&line) {
                Ok(Hello::Ready { spec, state_layout }) => Ok((spec, state_layout)),
                Ok(Hello::Failed { error }) => Err(error),
                Err(e) => Err(format!("the Gymnasium worker said something unreadable ({e}): {}", line.trim())),
            },
        }
    }

    /// Send what is buffered.
    fn flush(&mut self) -> io::Result<()> {
        if !self.to.buffer().is_empty() {
            self.to.flush()?;
        }
        Ok(())
    }
}

/// A Gymnasium env run by a worker process (which may host other envs of its group too).
pub struct RemoteEnv {
    spec: EnvSpec,
    state_layout: &'static str,
    worker: Arc<Mutex<Worker>>,
    /// This env's index inside its worker.
    index: u32,
    guard: EpisodeGuard,
}

/// Workers for `n` envs: as many as the machine has cores (at most `n`), each hosting an
/// even share, so that one message per worker carries a whole batch of steps.
fn workers_for(n: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    n.clamp(1, cores.max(1))
}

impl RemoteEnv {
    /// One env of `request` in a worker of its own.
    pub fn new(request: &GymRequest) -> Result<Self, EnvError> {
        Ok(Self::group(request, 1)?.pop().expect("one env"))
    }

    /// `n` envs of `request`, spread over `min(n, cores)` workers; env `i` lives in worker
    /// `i % workers`. The workers start in parallel.
    pub fn group(request: &GymRequest, n: usize) -> Result<Vec<Self>, EnvError> {
        let bridge = |msg| EnvError::Bridge { env: request.spec_id.clone(), msg };
        let w = workers_for(n);
        let counts: Vec<usize> = (0..w).map(|k| (n + w - 1 - k) / w).collect();
        let mut workers =
            counts.iter().map(|&c| Worker::spawn(request, c)).collect::<Result<Vec<_>, _>>().map_err(bridge)?;
        let mut described = None;
        for worker in &mut workers {
            let (spec, layout) = worker.greet().map_err(bridge)?;
            match &described {
                None => described = Some((spec, layout)),
                Some((s, _)) if *s == spec => {}
                Some(_) => return Err(bridge("two workers described the env differently".to_string())),
            }
        }
        let (spec, layout) = described.expect("at least one worker");
        let state_layout: &'static str = super::python::intern(layout);
        let workers: Vec<Arc<Mutex<Worker>>> = workers.into_iter().map(|w| Arc::new(Mutex::new(w))).collect();
        Ok((0..n)
            .map(|i| RemoteEnv {
                spec: spec.clone(),
                state_layout,
                worker: Arc::clone(&workers[i % w]),
                index: (i / w) as u32,
                guard: EpisodeGuard::new(),
            })
            .collect())
    }

    /// The worker, locked.
    fn worker(&self) -> MutexGuard<'_, Worker> {
        self.worker.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// A lost worker ends the program's use of this env: there is no state to recover.
    fn lost(&self, e: io::Error) -> ! {
        EnvFailure::raise(EnvError::Bridge {
            env: self.spec.id.clone(),
            msg: format!("the Gymnasium worker stopped answering ({e}); its error, if any, is above"),
        })
    }

    /// Read a reply's status; `Err(message)` for a failed request.
    fn status(w: &mut Worker) -> io::Result<Result<(), String>> {
        match read_u8(&mut w.from)? {
            OK => Ok(Ok(())),
            _ => Ok(Err(read_message(&mut w.from)?)),
        }
    }

    fn read_obs(w: &mut Worker, obs: &mut [f32]) -> io::Result<()> {
        for o in obs.iter_mut() {
            *o = read_f32(&mut w.from)?;
        }
        Ok(())
    }

    /// A worker's error message as ours (the worker's own `id: ` prefix dropped).
    fn failed(&self, msg: String) -> EnvError {
        let prefix = format!("{}: ", self.spec.id);
        let msg = msg.strip_prefix(&prefix).map(str::to_string).unwrap_or(msg);
        EnvError::Bridge { env: self.spec.id.clone(), msg }
    }

    /// Buffer a request's op and env index (sent by the next flush or receive).
    fn write_op(&self, w: &mut Worker, op: u8) -> io::Result<()> {
        w.to.write_all(&[op])?;
        w.to.write_all(&self.index.to_le_bytes())
    }

    fn write_reset(&self, seed: Option<u64>) -> io::Result<()> {
        let mut w = self.worker();
        self.write_op(&mut w, RESET)?;
        w.to.write_all(&[seed.is_some() as u8])?;
        w.to.write_all(&seed.unwrap_or(0).to_le_bytes())
    }

    fn read_reset(&self, obs: &mut [f32]) -> io::Result<Result<(), String>> {
        let mut w = self.worker();
        w.flush()?;
        Ok(match Self::status(&mut w)? {
            Ok(()) => Ok(Self::read_obs(&mut w, obs)?),
            Err(m) => Err(m),
        })
    }

    fn write_step(&self, action: Action<'_>, autoreset: bool) -> io::Result<()> {
        let mut w = self.worker();
        match action {
            Action::Discrete(a) => {
                self.write_op(&mut w, STEP_DISCRETE)?;
                w.to.write_all(&[autoreset as u8])?;
                w.to.write_all(&a.to_le_bytes())
            }
            Action::Continuous(v) => {
                self.write_op(&mut w, STEP_CONTINUOUS)?;
                w.to.write_all(&[autoreset as u8])?;
                w.to.write_all(&(v.len() as u32).to_le_bytes())?;
                v.iter().try_for_each(|x| w.to.write_all(&x.to_le_bytes()))
            }
        }
    }

    /// Read a step's answer into `obs`; with `reset_obs`, a step that ended its episode was
    /// followed by a reset in the worker, whose observation goes there.
    fn read_step(&self, obs: &mut [f32], reset_obs: Option<&mut [f32]>) -> io::Result<Result<StepOutcome, String>> {
        let mut w = self.worker();
        w.flush()?;
        if let Err(m) = Self::status(&mut w)? {
            return Ok(Err(m));
        }
        Self::read_obs(&mut w, obs)?;
        let reward = read_f64(&mut w.from)?;
        let terminated = read_u8(&mut w.from)? != 0;
        let truncated = read_u8(&mut w.from)? != 0;
        if let Some(r) = reset_obs.filter(|_| terminated || truncated) {
            Self::read_obs(&mut w, r)?;
        }
        Ok(Ok(StepOutcome { reward, cost: 0.0, terminated, truncated }))
    }

    fn request_state(&self) -> io::Result<Result<Vec<f64>, String>> {
        let mut w = self.worker();
        self.write_op(&mut w, GET_STATE)?;
        w.flush()?;
        if let Err(m) = Self::status(&mut w)? {
            return Ok(Err(m));
        }
        let n = read_u32(&mut w.from)? as usize;
        (0..n).map(|_| read_f64(&mut w.from)).collect::<io::Result<Vec<f64>>>().map(Ok)
    }

    fn request_set_state(&self, state: &[f64], obs: &mut [f32]) -> io::Result<Result<(), String>> {
        let mut w = self.worker();
        self.write_op(&mut w, SET_STATE)?;
        w.to.write_all(&(state.len() as u32).to_le_bytes())?;
        for x in state {
            w.to.write_all(&x.to_le_bytes())?;
        }
        w.flush()?;
        Ok(match Self::status(&mut w)? {
            Ok(()) => Ok(Self::read_obs(&mut w, obs)?),
            Err(m) => Err(m),
        })
    }
}

impl Pipelined for RemoteEnv {
    fn send_step(&mut self, action: Action<'_>) -> Result<(), EnvError> {
        self.guard.check_step(&self.spec, action)?;
        self.write_step(action, true).unwrap_or_else(|e| self.lost(e));
        Ok(())
    }

    fn recv_step(&mut self, obs: &mut [f32], final_obs: &mut [f32]) -> Result<StepOutcome, EnvError> {
        // the worker writes the last observation first; a finished episode's goes to final_obs
        match self.read_step(final_obs, Some(obs)) {
            Ok(Ok(out)) => {
                if !(out.terminated || out.truncated) {
                    obs.copy_from_slice(final_obs);
                }
                Ok(out)
            }
            Ok(Err(m)) => Err(self.failed(m)),
            Err(e) => self.lost(e),
        }
    }

    fn send_reset(&mut self, seed: Option<u64>) {
        self.write_reset(seed).unwrap_or_else(|e| self.lost(e));
    }

    fn flush(&mut self) {
        self.worker().flush().unwrap_or_else(|e| self.lost(e));
    }

    fn recv_reset(&mut self, obs: &mut [f32]) {
        match self.read_reset(obs) {
            Ok(Ok(())) => self.guard.started(),
            Ok(Err(m)) => EnvFailure::raise(self.failed(m)),
            Err(e) => self.lost(e),
        }
    }
}

impl Env for RemoteEnv {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) {
        self.send_reset(seed);
        self.recv_reset(obs);
    }

    fn step_into(&mut self, action: Action<'_>, obs: &mut [f32]) -> Result<StepOutcome, EnvError> {
        self.guard.check_step(&self.spec, action)?;
        self.write_step(action, false).unwrap_or_else(|e| self.lost(e));
        match self.read_step(obs, None) {
            Ok(Ok(out)) => {
                self.guard.stepped(out.terminated || out.truncated);
                Ok(out)
            }
            Ok(Err(m)) => Err(self.failed(m)),
            Err(e) => self.lost(e),
        }
    }

    fn state(&self) -> Vec<f64> {
        match self.request_state() {
            Ok(Ok(s)) => s,
            Ok(Err(m)) => EnvFailure::raise(self.failed(m)),
            Err(e) => self.lost(e),
        }
    }

    fn state_layout(&self) -> &'static str {
        self.state_layout
    }

    fn pipelined(&mut self) -> Option<&mut dyn Pipelined> {
        Some(self)
    }

    fn set_state_into(&mut self, state: &[f64], obs: &mut [f32]) -> Result<(), EnvError> {
        match self.request_set_state(state, obs) {
            Ok(Ok(())) => {
                self.guard.started();
                Ok(())
            }
            Ok(Err(m)) => Err(self.failed(m)),
            Err(e) => self.lost(e),
        }
    }
}
