//! The envs' generator against numpy: the draws of `Generator(PCG64(SeedSequence(seed)))`
//! recorded by `tests/fixtures/make_np_random.py`, bit for bit.

use magnets::envs::NpRandom;
use serde_json::Value;

#[test]
fn draws_equal_numpy() {
    let text = std::fs::read_to_string("tests/fixtures/np_random.json").unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    for case in v["cases"].as_array().unwrap() {
        let seed: u64 = case["seed"].as_str().unwrap().parse().unwrap();
        let mut r = NpRandom::from_seed(seed);
        for d in case["doubles"].as_array().unwrap() {
            assert_eq!(r.random(), d.as_f64().unwrap(), "seed {seed}: random()");
        }
        for u in case["uniforms"].as_array().unwrap() {
            assert_eq!(r.uniform(-0.05, 0.05), u.as_f64().unwrap(), "seed {seed}: uniform");
        }
        for m in case["mixed"].as_array().unwrap() {
            match m[0].as_str().unwrap() {
                "int" => assert_eq!(r.integers(-9999, 9999), m[1].as_i64().unwrap(), "seed {seed}: integers"),
                _ => assert_eq!(r.random(), m[1].as_f64().unwrap(), "seed {seed}: random() after integers"),
            }
        }
    }
}
