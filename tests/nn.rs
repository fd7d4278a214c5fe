//! Network IR: hand-computed outputs, JSON and NNet I/O (with normalization), MAGNets flattening.

use magnets::nn::{nnet, Dense, Magnets, NnError, ReluNet};
use rand::{RngExt, SeedableRng};

type Rng = rand::rngs::Xoshiro256PlusPlus;

/// 2 -> 2 (ReLU) -> 1: relu([x0 - x1 + 0.5, 2 x0 + 0.5 x1 - 1]) . [1, -2] + 0.25
fn small_net() -> ReluNet {
    ReluNet::new(vec![
        Dense::new(vec![vec![1.0, -1.0], vec![2.0, 0.5]], vec![0.5, -1.0], true).unwrap(),
        Dense::new(vec![vec![1.0, -2.0]], vec![0.25], false).unwrap(),
    ])
    .unwrap()
}

fn random_dense(rng: &mut Rng, n_in: usize, n_out: usize, relu: bool) -> Dense {
    let w = (0..n_out).map(|_| (0..n_in).map(|_| rng.random_range(-1.0..1.0)).collect()).collect();
    let b = (0..n_out).map(|_| rng.random_range(-0.5..0.5)).collect();
    Dense::new(w, b, relu).unwrap()
}

fn random_input(rng: &mut Rng, n: usize) -> Vec<f32> {
    (0..n).map(|_| rng.random_range(-3.0..3.0)).collect()
}

fn assert_close(a: &[f32], b: &[f32], tol: f32) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() <= tol * (1.0 + y.abs()), "{a:?} vs {b:?}");
    }
}

#[test]
fn outputs_match_hand_computation() {
    let net = small_net();
    // [1, 2]: z = [-0.5, 2] -> relu [0, 2] -> 0 - 4 + 0.25
    assert_eq!(net.eval(&[1.0, 2.0]), vec![-3.75]);
    // [-1, 0.5]: z = [-1, -2.75] -> relu [0, 0] -> 0.25
    assert_eq!(net.eval(&[-1.0, 0.5]), vec![0.25]);
    // [2, -1]: z = [3.5, 2.5] -> 3.5 - 5 + 0.25
    assert_eq!(net.eval(&[2.0, -1.0]), vec![-1.25]);
    assert_eq!(net.num_params(), 9);
}

#[test]
fn forward_reuses_a_workspace() {
    let net = small_net();
    let mut ws = net.workspace();
    let mut out = [0.0f32];
    for (x, want) in [([1.0, 2.0], -3.75), ([-1.0, 0.5], 0.25)] {
        net.forward(&x, &mut ws, &mut out);
        assert_eq!(out[0], want);
    }
}

#[test]
fn json_round_trip_and_bad_files() {
    let net = small_net();
    let text = serde_json::to_string(&net).unwrap();
    let back: ReluNet = serde_json::from_str(&text).unwrap();
    assert_eq!(back, net);
    let ragged = r#"{"layers":[{"w":[[1,2],[3]],"b":[0,0],"relu":true}]}"#;
    let e = serde_json::from_str::<ReluNet>(ragged).unwrap_err().to_string();
    assert!(e.contains("row 1 has 1 values"), "{e}");
    let mismatch = r#"{"layers":[{"w":[[1,2]],"b":[0],"relu":true},{"w":[[1,2]],"b":[0],"relu":false}]}"#;
    let e = serde_json::from_str::<ReluNet>(mismatch).unwrap_err().to_string();
    assert!(e.contains("layer 0 has 1 outputs but layer 1 has 2 inputs"), "{e}");
    let dir = std::env::temp_dir().join(format!("magnets-nn-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("net.json");
    net.save_json(&p).unwrap();
    assert_eq!(ReluNet::load_json(&p).unwrap(), net);
    std::fs::write(&p, "{not json").unwrap();
    assert!(matches!(ReluNet::load_json(&p), Err(NnError::Json { .. })));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn nnet_normalization_is_honoured_on_read() {
    // The small net behind input normalization x_n = (x - [1, 2]) / [2, 4] and output y = 5 y_n + 3.
    let text = "// test network\n2,2,1,2,\n2,2,1,\n0,\n-10,-10,\n10,10,\n1.0,2.0,3.0,\n2.0,4.0,5.0,\n\
                1,-1,\n2,0.5,\n0.5,\n-1,\n1,-2,\n0.25,\n";
    let read = nnet::parse(text, "test.nnet").unwrap();
    assert_eq!(read.input_min, vec![-10.0, -10.0]);
    assert_eq!(read.input_max, vec![10.0, 10.0]);
    // x = [3, 10] -> x_n = [1, 2] -> -3.75 -> 5 * -3.75 + 3
    assert_close(&read.net.eval(&[3.0, 10.0]), &[-15.75], 1e-6);
    // x = [-1, 4] -> x_n = [-1, 0.5] -> 0.25 -> 4.25
    assert_close(&read.net.eval(&[-1.0, 4.0]), &[4.25], 1e-6);
}

#[test]
fn nnet_errors_name_the_line() {
    let e = nnet::parse("2,2,1,2,\n2,2,1,\n0,\n-1,x,\n", "bad.nnet").unwrap_err().to_string();
    assert!(e.contains("bad.nnet: line 4") && e.contains("'x' is not a number"), "{e}");
    let e =
        nnet::parse("1,2,1,2,\n2,1,\n0,\n-1,-1,\n1,1,\n0,0,0,\n1,1,1,\n1,\n", "short.nnet").unwrap_err().to_string();
    assert!(e.contains("layer 1 weights"), "{e}");
}

#[test]
fn nnet_round_trip_preserves_outputs_for_any_activation_pattern() {
    let mut rng = Rng::seed_from_u64(3);
    // hidden ReLU, a linear hidden layer, and a final ReLU: the last two need NNet rewrites
    let net = ReluNet::new(vec![
        random_dense(&mut rng, 3, 5, true),
        random_dense(&mut rng, 5, 4, false),
        random_dense(&mut rng, 4, 2, true),
    ])
    .unwrap();
    let text = nnet::to_string(&net, &[-3.0; 3], &[3.0; 3]);
    let read = nnet::parse(&text, "rt.nnet").unwrap();
    for _ in 0..500 {
        let x = random_input(&mut rng, 3);
        assert_close(&read.net.eval(&x), &net.eval(&x), 1e-5);
    }
    // a plain NNet-shaped network comes back weight for weight
    let plain = ReluNet::new(vec![random_dense(&mut rng, 4, 6, true), random_dense(&mut rng, 6, 2, false)]).unwrap();
    let back = nnet::parse(&nnet::to_string(&plain, &[-1.0; 4], &[1.0; 4]), "plain.nnet").unwrap();
    assert_eq!(back.net, plain);
}

#[test]
fn magnets_evaluate_as_head_of_their_nets() {
    // two 1-input MAGNets: relu(2x - 1) and relu(-x + 0.5); head [[1, 3], [-1, 0]] + [0, 0.5]
    let m1 = ReluNet::new(vec![Dense::new(vec![vec![2.0]], vec![-1.0], true).unwrap()]).unwrap();
    let m2 = ReluNet::new(vec![Dense::new(vec![vec![-1.0]], vec![0.5], true).unwrap()]).unwrap();
    let head = Dense::new(vec![vec![1.0, 3.0], vec![-1.0, 0.0]], vec![0.0, 0.5], false).unwrap();
    let m = Magnets::new(vec![m1, m2], head).unwrap();
    // x = 1: h = [1, 0] -> [1, -0.5];  x = 0: h = [0, 0.5] -> [1.5, 0.5]
    assert_eq!(m.eval(&[1.0]), vec![1.0, -0.5]);
    assert_eq!(m.eval(&[0.0]), vec![1.5, 0.5]);
    assert_eq!(m.flatten().unwrap().eval(&[0.0]), vec![1.5, 0.5]);
}

#[test]
fn flattened_magnets_equal_unflattened_on_random_inputs() {
    let mut rng = Rng::seed_from_u64(11);
    let s = 4;
    let magnet = |rng: &mut Rng, k: usize, depth: usize| {
        let mut layers = vec![random_dense(rng, s, k, true)];
        for _ in 1..depth - 1 {
            layers.push(random_dense(rng, k, k, true));
        }
        layers.push(random_dense(rng, k, 1, true));
        ReluNet::new(layers).unwrap()
    };
    // k x k MAGNets of mixed sizes and one shallower net (padded with identity ReLUs)
    let nets = vec![magnet(&mut rng, 2, 3), magnet(&mut rng, 4, 3), magnet(&mut rng, 3, 2)];
    let head = random_dense(&mut rng, 3, 2, false);
    let m = Magnets::new(nets, head).unwrap();
    let flat = m.flatten().unwrap();
    assert_eq!(flat.in_dim(), s);
    assert_eq!(flat.out_dim(), 2);
    for _ in 0..2000 {
        let x = random_input(&mut rng, s);
        assert_close(&flat.eval(&x), &m.eval(&x), 1e-6);
    }
    let text = serde_json::to_string(&m).unwrap();
    assert_eq!(serde_json::from_str::<Magnets>(&text).unwrap(), m);
}

#[test]
fn magnets_reject_bad_shapes() {
    let two_out = ReluNet::new(vec![Dense::new(vec![vec![1.0], vec![1.0]], vec![0.0, 0.0], true).unwrap()]).unwrap();
    let head = Dense::new(vec![vec![1.0]], vec![0.0], false).unwrap();
    assert!(Magnets::new(vec![two_out], head.clone()).is_err());
    let one = ReluNet::new(vec![Dense::new(vec![vec![1.0]], vec![0.0], true).unwrap()]).unwrap();
    assert!(Magnets::new(vec![one.clone(), one], head).is_err());
}
