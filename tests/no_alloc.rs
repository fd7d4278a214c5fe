//! Hot paths allocate nothing: env steps (with autoreset) and network inference.

use magnets::envs::{registered, Action, ActionBatch, Space, VecEnv};
use magnets::nn::{DecisionTree, Dense, Guard, Leaf, Node, ReluNet};
use magnets::policy::{PolicyFile, PolicyKind, PolicyNet};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Whether this thread's allocations are counted: only the code under measurement's
    /// thread (the test harness's own threads allocate when they like, e.g. as a test starts).
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if COUNTING.try_with(Cell::get).unwrap_or(false) {
            ALLOCS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made on this thread while `f` runs (work `f` hands to other threads is not
/// seen: the `VecEnv` below runs on a one-thread pool, inside it).
fn allocations_during(f: impl FnOnce()) -> usize {
    let before = ALLOCS.load(Ordering::SeqCst);
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCS.load(Ordering::SeqCst) - before
}

// One test function: the counter is global, and tests in one binary run on parallel threads.
#[test]
fn hot_paths_do_not_allocate() {
    // The rapier2d envs (LunarLander, BipedalWalker) are the known exception: rapier2d's
    // `PhysicsWorld::step` allocates inside
    // itself (17-25 allocations a step, measured with this counter and attributed by
    // backtrace: the multibody's dynamic vectors in `update_acceleration`/`update_mass_matrix`,
    // the solver's multibody buffers, the continuous-collision pass, change tracking), which
    // this crate cannot change without patching rapier
    let on_rapier = |id: &str| id.starts_with("LunarLander") || id.starts_with("BipedalWalker");
    for entry in registered().iter().filter(|e| !on_rapier(e.id) && !e.is_bridged()) {
        let mut env = entry.make().unwrap();
        let spec = env.spec().clone();
        let mut obs = vec![0.0f32; spec.obs_dim()];
        let act = vec![0.5f32; spec.action_space.num_outputs()];
        env.reset_into(Some(0), &mut obs);
        let n = allocations_during(|| {
            for t in 0..3000i64 {
                let a = match spec.action_space {
                    Space::Discrete(k) => Action::Discrete(t % k as i64),
                    Space::Box(_) => Action::Continuous(&act),
                };
                let o = env.step_into(a, &mut obs).unwrap();
                if o.terminated || o.truncated {
                    env.reset_into(None, &mut obs);
                }
            }
        });
        assert_eq!(n, 0, "{}: step_into allocated {n} times", entry.id);
    }

    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    pool.install(|| {
        let mut venv = VecEnv::new("cartpole", 64).unwrap();
        venv.reset(0);
        let actions = vec![1i64; 64];
        venv.step(ActionBatch::Discrete(&actions)).unwrap();
        let n = allocations_during(|| {
            for _ in 0..600 {
                venv.step(ActionBatch::Discrete(&actions)).unwrap();
            }
        });
        assert_eq!(n, 0, "VecEnv::step allocated {n} times");
    });

    let net = ReluNet::new(vec![
        Dense::new(vec![vec![0.1; 4]; 64], vec![0.0; 64], true).unwrap(),
        Dense::new(vec![vec![0.1; 64]; 64], vec![0.0; 64], true).unwrap(),
        Dense::new(vec![vec![0.1; 64]; 2], vec![0.0; 2], false).unwrap(),
    ])
    .unwrap();
    let mut ws = net.workspace();
    let mut out = [0.0f32; 2];
    let n = allocations_during(|| {
        for i in 0..1000 {
            net.forward(&[i as f32, 0.0, 1.0, 2.0], &mut ws, &mut out);
        }
    });
    assert_eq!(n, 0, "ReluNet::forward allocated {n} times");

    // a decision-tree policy (an oblique guard, then an axis guard) through its runner
    let nodes = vec![
        Node::Split { guard: Guard { terms: vec![(2, 1.0), (3, 0.5)], threshold: 0.0 }, then: 1, otherwise: 2 },
        Node::Leaf(Leaf::Action(0)),
        Node::Split { guard: Guard::axis(0, 1.0), then: 3, otherwise: 4 },
        Node::Leaf(Leaf::Action(1)),
        Node::Leaf(Leaf::Action(0)),
    ];
    let policy = PolicyFile {
        env: "CartPole-v1".into(),
        kind: PolicyKind::Viper,
        action_space: Space::Discrete(2),
        layer_m: None,
        net: PolicyNet::Tree(DecisionTree::new(4, 2, nodes).unwrap()),
        log_std: None,
        live_neurons: None,
    };
    let mut runner = policy.runner();
    let n = allocations_during(|| {
        for i in 0..1000 {
            let _ = runner.act(&[i as f32 * 0.01, 0.0, 0.1 - i as f32 * 0.001, -0.2]);
        }
    });
    assert_eq!(n, 0, "a tree policy's runner allocated {n} times");
}
