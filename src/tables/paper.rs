//! The paper's values, printed beside ours. Only the values our sources quote are here (the
//! method's reference figures in DESIGN.md and the baselines' values in the table issue);
//! a cell whose paper value we do not have says so instead of guessing one.

/// The paper's Table 2 value of `row` (`original`, `modified`, `magnets`, `viper`, `pirl`)
/// on `env` (a Gymnasium id), where known.
pub fn table2(row: &str, env: &str) -> Option<f64> {
    let v = match (row, env) {
        ("magnets", "CartPole-v1") => 500.0,
        ("magnets", "MountainCarContinuous-v0") => 89.2,
        ("magnets", "Acrobot-v1") => -76.76,
        ("magnets", "LunarLander-v3") => 259.98,
        ("magnets", "BipedalWalker-v3") => 280.74,
        ("original", "BipedalWalker-v3") => 298.85,
        ("viper", "CartPole-v1") => 370.41,
        ("viper", "LunarLander-v3") => -382.83,
        ("viper", "Acrobot-v1") => -78.14,
        ("pirl", "CartPole-v1") => 500.0,
        ("pirl", "MountainCarContinuous-v0") => 84.71,
        ("pirl", "BipedalWalker-v3") => -61.76,
        _ => return None,
    };
    Some(v)
}

/// The paper's Table 8 value of MAGNets of size `k` x `k` at Layer-M `m` on `env`, where known.
pub fn table8(env: &str, m: usize, k: usize) -> Option<f64> {
    let v = match (env, m, k) {
        ("Acrobot-v1", 1, 6) => -78.86,
        ("Acrobot-v1", 1, 8) => -76.82,
        ("Acrobot-v1", 1, 10) => -70.34,
        ("LunarLander-v3", 4, 2) => 170.59,
        ("LunarLander-v3", 4, 3) => 180.84,
        ("LunarLander-v3", 4, 4) => 260.0,
        ("BipedalWalker-v3", 4, 4) => 222.04,
        ("BipedalWalker-v3", 4, 6) => 276.23,
        ("BipedalWalker-v3", 4, 8) => 280.0,
        _ => return None,
    };
    Some(v)
}

/// The paper's Table 7 value of MAGNets of size `k` x `k` at Layer-M `m` on `env`, where known.
pub fn table7(env: &str, m: usize, k: usize) -> Option<f64> {
    let env = env.strip_prefix("gym:").unwrap_or(env);
    let v = match (env, m, k) {
        ("Ant-v5", 4, 4) => 2286.0,
        ("Ant-v5", 10, 4) => 3966.0,
        ("Ant-v5", 14, 4) => 4636.0,
        ("Hopper-v5", 2, 8) => 199.0,
        ("Hopper-v5", 3, 8) => 274.0,
        ("Hopper-v5", 4, 8) => 1274.0,
        ("HalfCheetah-v5", 1, 4) => 825.0,
        ("HalfCheetah-v5", 2, 4) => 4420.0,
        ("HalfCheetah-v5", 4, 4) => 4615.0,
        _ => return None,
    };
    Some(v)
}

/// Table 7's sweep: (env alias, Layer-M, MAGNet size), the MuJoCo tasks of the Gymnasium bridge.
pub const TABLE7_SIZES: [(&str, usize, usize); 9] = [
    ("ant", 4, 4),
    ("ant", 10, 4),
    ("ant", 14, 4),
    ("hopper", 2, 8),
    ("hopper", 3, 8),
    ("hopper", 4, 8),
    ("halfcheetah", 1, 4),
    ("halfcheetah", 2, 4),
    ("halfcheetah", 4, 4),
];

/// Table 8's sweep: (env alias, Layer-M, MAGNet size).
pub const TABLE8_SIZES: [(&str, usize, usize); 9] = [
    ("acrobot", 1, 6),
    ("acrobot", 1, 8),
    ("acrobot", 1, 10),
    ("lunarlander", 4, 2),
    ("lunarlander", 4, 3),
    ("lunarlander", 4, 4),
    ("bipedalwalker", 4, 4),
    ("bipedalwalker", 4, 6),
    ("bipedalwalker", 4, 8),
];
