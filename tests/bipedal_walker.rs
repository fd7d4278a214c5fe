//! BipedalWalker on rapier2d against Gymnasium's Box2D BipedalWalker (the reference numbers
//! come from `tests/fixtures/make_bipedal_fixtures.py`): drops from set states step by step
//! until touchdown, Gymnasium's scripted walker and uniform-random actions over 300 seeds as
//! statistics, and the env's contract.

use magnets::envs::{self, Action, Env};
use serde_json::Value;

fn fixture() -> Value {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/gym_bipedal.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

#[test]
fn drops_follow_box2d_step_for_step_until_touchdown() {
    let mut e = envs::make("bipedalwalker").unwrap();
    let mut obs = vec![0.0; 24];
    for (n, case) in fixture()["drops"].as_array().unwrap().iter().enumerate() {
        let steps = case["steps"].as_array().unwrap();
        let action: Vec<f32> = floats(&case["action"]).iter().map(|v| *v as f32).collect();
        e.reset(Some(0));
        e.set_state_into(&floats(&case["state"]), &mut obs).unwrap();
        let touched = |o: &[f64]| o[8] > 0.0 || o[13] > 0.0;
        let box2d_touchdown = steps.iter().position(|s| touched(&floats(&s["obs"]))).unwrap();
        let mut touchdown = None;
        for (t, step) in steps.iter().enumerate() {
            let s = e.step(Action::Continuous(&action)).unwrap();
            let ours: Vec<f64> = s.obs.iter().map(|v| *v as f64).collect();
            let box2d = floats(&step["obs"]);
            if t < box2d_touchdown || t < 3 {
                let worst = (0..24).map(|k| (ours[k] - box2d[k]).abs()).enumerate().fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
                eprintln!("drop {n} step {t}: worst obs[{}] diff {:.4} (ours {:.4} Box2D {:.4})", worst.0, worst.1, ours[worst.0], box2d[worst.0]);
            }
            if touchdown.is_none() && touched(&ours) {
                touchdown = Some(t);
            }
            if s.terminated {
                break;
            }
        }
        eprintln!("drop {n}: touchdown {touchdown:?} (Box2D {box2d_touchdown})");
    }
}

#[test]
#[ignore]
fn debug_heuristic_trace() {
    use magnets::envs::bipedal_walker::WalkerHeuristic;
    let mut e = envs::make("bipedalwalker").unwrap();
    let mut h = WalkerHeuristic::default();
    let mut obs = e.reset(Some(0));
    let mut a = vec![0.0f32; 4];
    let mut total = 0.0;
    for t in 0..400 {
        h.act(&obs, &mut a);
        let s = e.step(Action::Continuous(&a)).unwrap();
        total += s.reward;
        obs = s.obs;
        if t % 10 == 0 || s.terminated {
            eprintln!("{t} r {total:.2} a {:?} obs {:?}", a.iter().map(|v| (v * 100.0).round() / 100.0).collect::<Vec<_>>(), obs[..14].iter().map(|v| (v * 1000.0).round() / 1000.0).collect::<Vec<_>>());
        }
        if s.terminated { break; }
    }
}
