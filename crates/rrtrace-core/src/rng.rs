//! Random sources. Every run is seeded and the seed is logged with it.
//!
//! [`ChaChaSource`] is the default (ChaCha8, portable and fast). [`PythonRandom`] reproduces
//! CPython's `random.Random(seed)` stream so a run can replay a Python prototype exactly.

use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// What a planner draws from. All draws are deterministic functions of the seed.
pub trait PlannerRng {
    /// The source's name as recorded (`"chacha"`, `"python"`).
    fn name(&self) -> &'static str;

    /// The seed it was created from.
    fn seed(&self) -> u64;

    /// A float uniform in `[0, 1)` (53 random bits), like Python's `random()`.
    fn random(&mut self) -> f64;

    /// `a + (b - a) * random()`, exactly Python's `uniform(a, b)`.
    fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.random()
    }

    /// An integer uniform in `[0, n)`, `n > 0`.
    fn below(&mut self, n: u64) -> u64;

    /// Two distinct indices from `0..n` (`n >= 2`), in draw order: Python's `sample(range(n), 2)`.
    fn sample_two(&mut self, n: u64) -> (u64, u64) {
        let i = self.below(n);
        let mut j = self.below(n - 1);
        if j >= i {
            j += 1;
        }
        (i, j)
    }
}

/// Which random source a run used; recorded in every file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum RngKind {
    /// ChaCha8 seeded from the u64 seed (rand_chacha's `seed_from_u64`).
    Chacha,
    /// CPython 3.11's Mersenne Twister, seeded as `random.Random(seed)`.
    Python,
}

impl RngKind {
    /// The name written in files and `--json`.
    pub fn name(self) -> &'static str {
        match self {
            RngKind::Chacha => "chacha",
            RngKind::Python => "python",
        }
    }
}

/// The default source: ChaCha8.
#[derive(Debug, Clone)]
pub struct ChaChaSource {
    rng: ChaCha8Rng,
    seed: u64,
}

impl ChaChaSource {
    /// Seeded from `seed`.
    pub fn new(seed: u64) -> Self {
        ChaChaSource { rng: ChaCha8Rng::seed_from_u64(seed), seed }
    }
}

impl PlannerRng for ChaChaSource {
    fn name(&self) -> &'static str {
        "chacha"
    }
    fn seed(&self) -> u64 {
        self.seed
    }
    fn random(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    fn below(&mut self, n: u64) -> u64 {
        // Lemire's unbiased method with rejection: deterministic and portable.
        debug_assert!(n > 0);
        let zone = u64::MAX - (u64::MAX - n + 1) % n;
        loop {
            let v = self.rng.next_u64();
            if v <= zone {
                return v % n;
            }
        }
    }
}

/// MT19937 as CPython's `random.Random(seed)` (int seed) builds it.
#[derive(Clone)]
pub struct PythonRandom {
    mt: Box<[u32; 624]>,
    index: usize,
    seed: u64,
}

impl std::fmt::Debug for PythonRandom {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "PythonRandom {{ index: {} }}", self.index)
    }
}

impl PythonRandom {
    /// `random.Random(seed)`: `init_by_array` over the 32-bit words of `|seed|` (seed 0 is `[0]`).
    pub fn new(seed: u64) -> Self {
        let key: Vec<u32> = if seed >> 32 == 0 { vec![seed as u32] } else { vec![seed as u32, (seed >> 32) as u32] };
        let mut r = PythonRandom { mt: Box::new([0; 624]), index: 624, seed };
        r.init_genrand(19650218);
        let (n, klen) = (624usize, key.len());
        let (mut i, mut j) = (1usize, 0usize);
        for _ in 0..n.max(klen) {
            let prev = r.mt[i - 1] ^ (r.mt[i - 1] >> 30);
            r.mt[i] = (r.mt[i] ^ prev.wrapping_mul(1664525)).wrapping_add(key[j]).wrapping_add(j as u32);
            i += 1;
            j += 1;
            if i >= n {
                r.mt[0] = r.mt[n - 1];
                i = 1;
            }
            if j >= klen {
                j = 0;
            }
        }
        for _ in 0..n - 1 {
            let prev = r.mt[i - 1] ^ (r.mt[i - 1] >> 30);
            r.mt[i] = (r.mt[i] ^ prev.wrapping_mul(1566083941)).wrapping_sub(i as u32);
            i += 1;
            if i >= n {
                r.mt[0] = r.mt[n - 1];
                i = 1;
            }
        }
        r.mt[0] = 0x8000_0000;
        r.index = 624;
        r
    }

    fn init_genrand(&mut self, s: u32) {
        self.mt[0] = s;
        for i in 1..624 {
            let prev = self.mt[i - 1] ^ (self.mt[i - 1] >> 30);
            self.mt[i] = 1812433253u32.wrapping_mul(prev).wrapping_add(i as u32);
        }
        self.index = 624;
    }

    /// The next 32-bit output (`genrand_uint32`).
    pub fn next_u32(&mut self) -> u32 {
        const UPPER: u32 = 0x8000_0000;
        const LOWER: u32 = 0x7fff_ffff;
        if self.index >= 624 {
            for k in 0..624 {
                let y = (self.mt[k] & UPPER) | (self.mt[(k + 1) % 624] & LOWER);
                let mag = if y & 1 == 1 { 0x9908_b0df } else { 0 };
                self.mt[k] = self.mt[(k + 397) % 624] ^ (y >> 1) ^ mag;
            }
            self.index = 0;
        }
        let mut y = self.mt[self.index];
        self.index += 1;
        y ^= y >> 11;
        y ^= (y << 7) & 0x9d2c_5680;
        y ^= (y << 15) & 0xefc6_0000;
        y ^ (y >> 18)
    }

    /// `getrandbits(k)` for `0 < k <= 64`.
    pub fn getrandbits(&mut self, k: u32) -> u64 {
        if k <= 32 {
            return (self.next_u32() >> (32 - k)) as u64;
        }
        // CPython fills words least significant first; the last word is shifted down.
        let lo = self.next_u32() as u64;
        let hi = (self.next_u32() >> (64 - k)) as u64;
        lo | (hi << 32)
    }

    /// `_randbelow_with_getrandbits(n)`.
    fn randbelow(&mut self, n: u64) -> u64 {
        let k = 64 - n.leading_zeros();
        loop {
            let r = self.getrandbits(k);
            if r < n {
                return r;
            }
        }
    }
}

impl PlannerRng for PythonRandom {
    fn name(&self) -> &'static str {
        "python"
    }
    fn seed(&self) -> u64 {
        self.seed
    }
    fn random(&mut self) -> f64 {
        let a = (self.next_u32() >> 5) as f64;
        let b = (self.next_u32() >> 6) as f64;
        (a * 67108864.0 + b) * (1.0 / 9007199254740992.0)
    }

    fn below(&mut self, n: u64) -> u64 {
        self.randbelow(n)
    }

    /// CPython 3.11's `sample(range(n), 2)`: for `n <= setsize` (21 for k = 2) the pool
    /// algorithm, otherwise set-based selection with re-draws; both draw `_randbelow` the same way
    /// up to the returned pair.
    fn sample_two(&mut self, n: u64) -> (u64, u64) {
        // setsize = 21 for k <= 5: n <= 21 uses the pool.
        if n <= 21 {
            // pool = list(range(n)); j = randbelow(n - i); result[i] = pool[j]; pool[j] = pool[n - i - 1]
            let j0 = self.randbelow(n);
            let first = j0;
            let j1 = self.randbelow(n - 1);
            // After the swap pool[j0] = n - 1; all other entries are themselves.
            let second = if j1 == j0 { n - 1 } else { j1 };
            (first, second)
        } else {
            let first = self.randbelow(n);
            loop {
                let j = self.randbelow(n);
                if j != first {
                    return (first, j);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn python_random_matches_cpython() {
        // python3 -c "import random; r = random.Random(0); print([r.random() for _ in range(3)])"
        let mut r = PythonRandom::new(0);
        assert_eq!(r.random(), 0.8444218515250481);
        assert_eq!(r.random(), 0.7579544029403025);
        assert_eq!(r.random(), 0.420571580830845);
        // random.Random(17).uniform(0, 10)
        let mut r = PythonRandom::new(17);
        assert_eq!(r.uniform(0.0, 10.0), 5.219839097124932);
        // random.Random(2**40 + 5).random()
        let mut r = PythonRandom::new((1 << 40) + 5);
        assert_eq!(r.random(), 0.5043802970418443);
    }

    #[test]
    fn python_sample_matches_cpython() {
        // [random.Random(s).sample(range(n), 2) for (s, n) in ((0, 34), (1, 5), (3, 25), (4, 26), (5, 200))]
        for (seed, n, want) in [
            (0u64, 34u64, (24u64, 26u64)),
            (1, 5, (1, 0)),
            (3, 25, (7, 18)),
            (4, 26, (7, 9)),
            (5, 200, (159, 65)),
            (6, 21, (18, 2)),
            (7, 22, (10, 4)),
        ] {
            assert_eq!(PythonRandom::new(seed).sample_two(n), want, "seed {seed} n {n}");
        }
    }

    #[test]
    fn chacha_is_deterministic_and_in_range() {
        let (mut a, mut b) = (ChaChaSource::new(7), ChaChaSource::new(7));
        for _ in 0..1000 {
            let x = a.random();
            assert_eq!(x, b.random());
            assert!((0.0..1.0).contains(&x));
            assert!(a.below(10) < 10);
            b.below(10);
        }
    }
}
