//! numpy's `Generator(PCG64(SeedSequence(seed)))`: the generator Gymnasium's
//! `utils.seeding.np_random(seed)` makes for `env.reset(seed=seed)`, so that a native env
//! reset with a seed starts where Gymnasium's env reset with that seed starts.
//!
//! Ported from numpy's algorithms (`bit_generator.pyx`: SeedSequence's hash mixing and
//! `generate_state`; `pcg64.h`: the 128-bit LCG with the XSL-RR output; `distributions.c`:
//! `next_double`, `random_uniform` and the bounded integers by Lemire's method). Checked draw
//! by draw against numpy in `tests/np_random.rs` (fixture from `tests/fixtures/make_np_random.py`).

/// PCG64's default 128-bit LCG multiplier.
const PCG_MULT: u128 = (2549297995355413924u128 << 64) | 4865540595714422341u128;

// SeedSequence's hashing constants
const INIT_A: u32 = 0x43b0_d7e5;
const MULT_A: u32 = 0x931e_8875;
const INIT_B: u32 = 0x8b51_f9dd;
const MULT_B: u32 = 0x58f3_8ded;
const MIX_MULT_L: u32 = 0xca01_f9dd;
const MIX_MULT_R: u32 = 0x4973_f715;
const XSHIFT: u32 = 16;
const POOL_SIZE: usize = 4;

/// numpy's PCG64 generator with its buffered 32-bit half (`next_uint32` hands out a 64-bit
/// draw in two halves, low first).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NpRandom {
    state: u128,
    inc: u128,
    half: Option<u32>,
}

fn hashmix(value: u32, hash_const: &mut u32) -> u32 {
    let mut v = value ^ *hash_const;
    *hash_const = hash_const.wrapping_mul(MULT_A);
    v = v.wrapping_mul(*hash_const);
    v ^ (v >> XSHIFT)
}

fn mix(x: u32, y: u32) -> u32 {
    let r = MIX_MULT_L.wrapping_mul(x).wrapping_sub(MIX_MULT_R.wrapping_mul(y));
    r ^ (r >> XSHIFT)
}

/// SeedSequence(seed)'s entropy pool: the seed as little-endian 32-bit words, hash-mixed.
fn pool(seed: u64) -> [u32; POOL_SIZE] {
    let words = [seed as u32, (seed >> 32) as u32];
    let entropy = &words[..if seed >> 32 == 0 { 1 } else { 2 }];
    let mut hash_const = INIT_A;
    let mut mixer = [0u32; POOL_SIZE];
    for (i, m) in mixer.iter_mut().enumerate() {
        *m = hashmix(entropy.get(i).copied().unwrap_or(0), &mut hash_const);
    }
    for src in 0..POOL_SIZE {
        for dst in 0..POOL_SIZE {
            if src != dst {
                let h = hashmix(mixer[src], &mut hash_const);
                mixer[dst] = mix(mixer[dst], h);
            }
        }
    }
    mixer
}

/// SeedSequence's `generate_state(4, np.uint64)`.
fn generate_state(pool: &[u32; POOL_SIZE]) -> [u64; 4] {
    let mut hash_const = INIT_B;
    let mut words = [0u32; 8];
    for (i, w) in words.iter_mut().enumerate() {
        let mut v = pool[i % POOL_SIZE] ^ hash_const;
        hash_const = hash_const.wrapping_mul(MULT_B);
        v = v.wrapping_mul(hash_const);
        *w = v ^ (v >> XSHIFT);
    }
    std::array::from_fn(|i| words[2 * i] as u64 | (words[2 * i + 1] as u64) << 32)
}

impl NpRandom {
    /// `np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed)))`.
    pub fn from_seed(seed: u64) -> Self {
        let s = generate_state(&pool(seed));
        let init_state = (s[0] as u128) << 64 | s[1] as u128;
        let init_seq = (s[2] as u128) << 64 | s[3] as u128;
        let mut r = NpRandom { state: 0, inc: (init_seq << 1) | 1, half: None };
        r.step();
        r.state = r.state.wrapping_add(init_state);
        r.step();
        r
    }

    fn step(&mut self) {
        self.state = self.state.wrapping_mul(PCG_MULT).wrapping_add(self.inc);
    }

    /// The next 64-bit draw (`next_uint64`).
    pub fn next_u64(&mut self) -> u64 {
        self.step();
        let s = self.state;
        (((s >> 64) as u64) ^ (s as u64)).rotate_right((s >> 122) as u32)
    }

    /// The next 32-bit draw (`next_uint32`): the buffered high half, else the low half of a new draw.
    pub fn next_u32(&mut self) -> u32 {
        if let Some(h) = self.half.take() {
            return h;
        }
        let v = self.next_u64();
        self.half = Some((v >> 32) as u32);
        v as u32
    }

    /// A double in [0, 1) (`Generator.random()`): the top 53 bits of a 64-bit draw.
    pub fn random(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / 9007199254740992.0)
    }

    /// `Generator.uniform(low, high)`: `low + (high - low) * random()`.
    pub fn uniform(&mut self, low: f64, high: f64) -> f64 {
        low + (high - low) * self.random()
    }

    /// `Generator.integers(low, high)` (int64, `high` excluded) for ranges below 2^32, by
    /// Lemire's method on 32-bit draws as numpy draws them.
    pub fn integers(&mut self, low: i64, high: i64) -> i64 {
        assert!(high > low && (high - low) as u64 <= u32::MAX as u64, "integers: range {low}..{high}");
        let rng = (high - low - 1) as u32;
        if rng == 0 {
            return low;
        }
        let excl = rng.wrapping_add(1);
        let mut m = self.next_u32() as u64 * excl as u64;
        let mut leftover = m as u32;
        if leftover < excl {
            let threshold = (u32::MAX - rng) % excl;
            while leftover < threshold {
                m = self.next_u32() as u64 * excl as u64;
                leftover = m as u32;
            }
        }
        low + (m >> 32) as i64
    }
}
