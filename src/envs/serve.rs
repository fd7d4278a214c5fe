//! `env serve`: a JSON-lines protocol on a reader/writer pair so that any external
//! controller or checker can drive an env.
//!
//! Requests, one JSON object per line:
//! - `{"reset": {"seed": 3}}`, `{"reset": {"state": [..]}}` or `{"reset": {}}` →
//!   `{"obs": [..], "state": [..]}`; with both a seed and a state, the seed's episode starts
//!   and the state is then set in it (BipedalWalker's terrain follows the seed, not the state)
//! - `{"step": 1}` (discrete) or `{"step": [0.3]}` (continuous) →
//!   `{"obs": [..], "reward": r, "terminated": b, "truncated": b, "state": [..]}`, plus
//!   `"cost": c` on every step answer of a safety task (`Env::has_costs`)
//! - `{"spec": null}` → the env's spec.
//!
//! A bad line gets `{"error": "..."}` and serving goes on; end of input ends serving.
//! Continuous actions must lie inside the action space here (the library's `Env::step`
//! accepts out-of-range values the way Gymnasium does, e.g. for clipping inside the env).

use super::{Action, Env, EnvSpec, Space};
use serde::Serialize;
use serde_json::{Map, Value};
use std::io::{BufRead, Write};

/// One reply line. Observations stay f32 so they print in their shortest exact form.
#[derive(Serialize)]
#[serde(untagged)]
pub enum Reply {
    Reset {
        obs: Vec<f32>,
        state: Vec<f64>,
    },
    Step {
        obs: Vec<f32>,
        reward: f64,
        #[serde(skip_serializing_if = "Option::is_none")]
        cost: Option<f64>,
        terminated: bool,
        truncated: bool,
        state: Vec<f64>,
    },
    Spec(SpecReply),
    Error {
        error: String,
    },
}

/// The spec as the protocol reports it, plus the internal state layout.
#[derive(Serialize)]
pub struct SpecReply {
    #[serde(flatten)]
    spec: EnvSpec,
    state_layout: Vec<&'static str>,
}

/// Serve `env` over JSON lines until `input` ends. Only I/O errors stop it.
pub fn serve(env: &mut dyn Env, input: impl BufRead, mut output: impl Write) -> std::io::Result<()> {
    for line in input.lines() {
        let line = line?;
        if line.trim().is_empty() {
            continue;
        }
        let reply = handle_line(env, &line).unwrap_or_else(|error| Reply::Error { error });
        serde_json::to_writer(&mut output, &reply)?;
        output.write_all(b"\n")?;
        output.flush()?;
    }
    Ok(())
}

/// Answer one request line, or say what is wrong with it.
pub fn handle_line(env: &mut dyn Env, line: &str) -> Result<Reply, String> {
    let v: Value = serde_json::from_str(line).map_err(|e| format!("malformed JSON: {e}"))?;
    let obj = v.as_object().ok_or("a request must be a JSON object such as {\"step\": 1}")?;
    if obj.len() != 1 {
        return Err(format!("a request has exactly one key (reset, step or spec); got {}", obj.len()));
    }
    let (cmd, arg) = obj.iter().next().expect("one key");
    match cmd.as_str() {
        "reset" => reset(env, arg),
        "step" => step(env, arg),
        "spec" => Ok(Reply::Spec(spec_reply(env))),
        other => Err(format!("unknown command '{other}'; use reset, step or spec")),
    }
}

/// The spec reply of `env`.
pub fn spec_reply(env: &dyn Env) -> SpecReply {
    SpecReply { spec: env.spec().clone(), state_layout: env.state_layout().split(", ").collect() }
}

fn reset(env: &mut dyn Env, arg: &Value) -> Result<Reply, String> {
    let empty = Map::new();
    let opts = match arg {
        Value::Null => &empty,
        Value::Object(m) => m,
        _ => return Err("reset takes an object: {\"seed\": N} or {\"state\": [...]}".into()),
    };
    if let Some(k) = opts.keys().find(|k| *k != "seed" && *k != "state") {
        return Err(format!("unknown reset option '{k}'; use seed or state"));
    }
    let seed = match opts.get("seed") {
        Some(s) => Some(s.as_u64().ok_or_else(|| format!("seed must be a non-negative integer, got {s}"))?),
        None => None,
    };
    let state = opts.get("state").map(|s| number_array(s, "state")).transpose()?;
    // with both, the seed's episode first (its terrain, for BipedalWalker), then the state
    let mut obs = match (seed, &state) {
        (None, Some(_)) => Vec::new(),
        _ => env.reset(seed),
    };
    if let Some(state) = state {
        obs = env.set_state(&state).map_err(|e| e.to_string())?;
    }
    Ok(Reply::Reset { obs, state: env.state() })
}

fn step(env: &mut dyn Env, arg: &Value) -> Result<Reply, String> {
    let continuous: Vec<f32>;
    let action = match env.spec().action_space.clone() {
        Space::Discrete(n) => {
            let a = arg.as_i64().ok_or_else(|| format!("this env takes an integer action in 0..{n}, got {arg}"))?;
            Action::Discrete(a)
        }
        Space::Box(b) => {
            let box_desc = super::space::describe_box(&b);
            continuous = number_array(arg, "action")
                .map_err(|_| format!("this env takes an array of {} numbers in {box_desc}, got {arg}", b.dim()))?
                .into_iter()
                .map(|x| x as f32)
                .collect();
            if continuous.len() == b.dim() && !b.contains(&continuous) {
                return Err(format!("action {continuous:?} is outside the action space {box_desc}"));
            }
            Action::Continuous(&continuous)
        }
    };
    let s = env.step(action).map_err(|e| e.to_string())?;
    Ok(Reply::Step {
        obs: s.obs,
        reward: s.reward,
        cost: env.has_costs().then_some(s.cost),
        terminated: s.terminated,
        truncated: s.truncated,
        state: env.state(),
    })
}

fn number_array(v: &Value, what: &str) -> Result<Vec<f64>, String> {
    let arr = v.as_array().ok_or_else(|| format!("{what} must be an array of numbers, got {v}"))?;
    arr.iter().map(|x| x.as_f64().ok_or_else(|| format!("{what} must contain only numbers, got {x}"))).collect()
}
