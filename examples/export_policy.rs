//! Export a policy as programs: a trained policy file (or, without one, CartPole's hand-written
//! controller written as a one-layer network) into Python, C and Rust, each with no
//! dependencies, and the network formats verifiers read (ONNX, NNet).
//!
//!     cargo run --release --example export_policy [POLICY.json ENV] [--out DIR]

use magnets::envs::make;
use magnets::export::{ExportInput, Format};
use magnets::policy::PolicyFile;
use magnets::progress::Silent;
use magnets::stages::export::{run, ExportOptions};
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let out = match args.iter().position(|a| a == "--out") {
        Some(k) if k + 1 < args.len() => PathBuf::from(args.drain(k..k + 2).nth(1).expect("two taken")),
        Some(_) => return Err("--out needs a directory".into()),
        None => std::env::temp_dir().join("magnets-export-example"),
    };
    let (policy, env) = match &args[..] {
        [path, env] => (PolicyFile::load_for(path.as_ref(), env)?.0, env.clone()),
        [] => {
            // push right when 0.1 x + 0.5 x' + theta + 0.5 theta' > 0 (logits of left, right)
            let net = serde_json::json!({ "layers": [
                { "w": [[0.0, 0.0, 0.0, 0.0], [0.1, 0.5, 1.0, 0.5]], "b": [0.0, 0.0], "relu": false }
            ] });
            let path = std::env::temp_dir().join(format!("magnets-example-net-{}.json", std::process::id()));
            std::fs::write(&path, net.to_string())?;
            let policy = PolicyFile::load_for(&path, "cartpole")?.0;
            std::fs::remove_file(&path)?;
            (policy, "cartpole".to_string())
        }
        _ => return Err("give a policy file and its env, or nothing".into()),
    };
    let spec = make(&env)?.spec().clone();
    let input = ExportInput {
        policy: &policy,
        names: spec.observation_names.clone(),
        observation_space: spec.observation_space.clone(),
        grid: None,
        report: None,
        decimals: None,
        c_tables: false,
    };
    let formats = [Format::Python, Format::C, Format::Rust, Format::Onnx, Format::Nnet];
    let opts = ExportOptions { input, formats: &formats, out: &out, rounded_episodes: None };
    run(&opts, &Silent)?;
    println!("{}:", out.display());
    println!("{}", std::fs::read_to_string(out.join("policy.py"))?);
    Ok(())
}
