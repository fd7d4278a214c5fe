//! Decide a VNN-LIB property on a network, as a VNN-COMP tool does: is there an input in the
//! property's box whose outputs meet its constraints (sat, with the counterexample), or none
//! (unsat)?
//!
//!     cargo run --release --example verify_vnnlib [NET.onnx PROPERTY.vnnlib]
//!
//! Without arguments it decides the first instance of the committed suite
//! `tests/fixtures/vnncomp/` (a random 8x32x32x4 ReLU network).

use magnets::stages::property::{run, PropertyOptions};
use magnets::verify::property::Answer;
use std::path::PathBuf;
use std::time::{Duration, Instant};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let suite = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/vnncomp");
    let args: Vec<PathBuf> = std::env::args_os().skip(1).map(PathBuf::from).collect();
    let (net, property) = match &args[..] {
        [net, property] => (net.clone(), property.clone()),
        [] => (
            suite.join("onnx/net000_random_8x32x32x4_s0.onnx"),
            suite.join("vnnlib/net000_random_8x32x32x4_s0_p0_or.vnnlib"),
        ),
        _ => return Err("give a network and a property, or nothing".into()),
    };
    let opts = PropertyOptions {
        net: &net,
        property: &property,
        deadline: Instant::now() + Duration::from_secs(60),
        max_boxes: 200_000,
        split_rule: Default::default(),
        out: None,
    };
    let out = run(&opts)?;
    match &out.decided.answer {
        Answer::Sat { x, y } => println!("sat: the input {x:?} gives the outputs {y:?}"),
        Answer::Unsat => println!("unsat: no input of the box meets the constraints"),
        other => println!("undecided: {other:?}"),
    }
    println!("({} disjuncts, decided by {}, {:.3} s)", out.disjuncts, out.decided.how, out.seconds);
    Ok(())
}
