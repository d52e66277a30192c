//! Reproducible random streams and the noise processes built on them.
//!
//! Every random stream of a run is derived from the run seed and a stable name
//! ("mocap/drone-1", "lidar/ugv", "link/…") and nothing else, so adding a sensor or a
//! link never shifts the numbers another one sees, and a run replays bit for bit on any
//! platform.
//!
//! Derivation (stable by construction; pinned by the tests below):
//! 1. `h = FNV-1a-64(seed.to_le_bytes() ‖ name.as_bytes())` (offset basis
//!    `0xcbf29ce484222325`, prime `0x100000001b3`). The seed has a fixed width, so the
//!    concatenation is unambiguous.
//! 2. The 32-byte ChaCha key is four successive SplitMix64 outputs (Steele, Lea &
//!    Flood 2014) started at `h`, each written little-endian; SplitMix64's finaliser
//!    spreads FNV's weak avalanche over the whole key.
//! 3. The generator is `ChaCha8Rng::from_seed(key)` (stream 0, word 0).
//!
//! `std`'s `DefaultHasher`/`RandomState` are deliberately not used: their output is
//! not guaranteed stable across Rust releases.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

const FNV_OFFSET_BASIS: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// FNV-1a, 64-bit, over `bytes`, continuing from `state`.
fn fnv1a64(state: u64, bytes: &[u8]) -> u64 {
    bytes
        .iter()
        .fold(state, |h, &b| (h ^ u64::from(b)).wrapping_mul(FNV_PRIME))
}

/// One SplitMix64 step: advances `state` and returns the next output.
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The 32-byte ChaCha key of the stream `name` of the run `seed` (see the module docs).
pub fn stream_key(seed: u64, name: &str) -> [u8; 32] {
    let h = fnv1a64(
        fnv1a64(FNV_OFFSET_BASIS, &seed.to_le_bytes()),
        name.as_bytes(),
    );
    let mut state = h;
    let mut key = [0u8; 32];
    for word in key.chunks_exact_mut(8) {
        word.copy_from_slice(&splitmix64(&mut state).to_le_bytes());
    }
    key
}

/// The random stream `name` of the run `seed`: a portable, reproducible ChaCha8 generator.
pub fn stream(seed: u64, name: &str) -> ChaCha8Rng {
    ChaCha8Rng::from_seed(stream_key(seed, name))
}

/// A first-order Gauss–Markov process (a stationary Ornstein–Uhlenbeck process sampled
/// exactly): `x_{k+1} = φ x_k + σ √(1−φ²) w_k`, `φ = exp(−Δt/τ)`, `w_k ~ N(0, 1)`.
///
/// Its stationary standard deviation is `σ` and its autocorrelation `exp(−|Δt|/τ)`,
/// whatever the (possibly irregular) sampling intervals. It is the usual model of slowly
/// varying GNSS position errors (e.g. Rankin 1994; Groves, *Principles of GNSS, Inertial,
/// and Multisensor Integrated Navigation Systems*, §9.4).
#[derive(Clone, Debug)]
pub struct GaussMarkov {
    sigma: f64,
    tau_s: f64,
    state: Option<f64>,
    white: Normal<f64>,
}

impl GaussMarkov {
    /// A process with stationary standard deviation `sigma` (≥ 0) and correlation time
    /// `tau_s` (> 0 s). Its first value is drawn from the stationary distribution.
    pub fn new(sigma: f64, tau_s: f64) -> Self {
        Self {
            sigma,
            tau_s,
            state: None,
            white: Normal::new(0.0, 1.0).expect("unit normal"),
        }
    }

    /// The current value, if the process has been stepped at least once.
    pub fn value(&self) -> Option<f64> {
        self.state
    }

    /// Advances the process by `dt_s` seconds and returns its new value.
    pub fn step<R: Rng + ?Sized>(&mut self, dt_s: f64, rng: &mut R) -> f64 {
        let w = self.white.sample(rng);
        let x = match self.state {
            None => self.sigma * w,
            Some(x) => {
                let phi = (-dt_s / self.tau_s).exp();
                phi * x + self.sigma * (1.0 - phi * phi).sqrt() * w
            }
        };
        self.state = Some(x);
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_matches_the_published_test_vectors() {
        assert_eq!(fnv1a64(FNV_OFFSET_BASIS, b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(FNV_OFFSET_BASIS, b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(FNV_OFFSET_BASIS, b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn splitmix64_matches_the_reference_sequence() {
        let mut s = 0;
        assert_eq!(splitmix64(&mut s), 0xe220_a839_7b1d_cdaf);
        assert_eq!(splitmix64(&mut s), 0x6e78_9e6a_a1b9_65f4);
    }

    #[test]
    fn stream_keys_are_pinned_so_runs_replay_across_releases() {
        let key = stream_key(42, "mocap/drone-1");
        assert_eq!(&key[..8], &PINNED_KEY_PREFIX);
        let mut rng = stream(42, "mocap/drone-1");
        assert_eq!(rng.next_u64(), PINNED_FIRST_OUTPUT);
    }

    /// First key word of ("mocap/drone-1", seed 42), checked against an independent
    /// implementation of the derivation in the module docs.
    const PINNED_KEY_PREFIX: [u8; 8] = [135, 156, 223, 216, 61, 199, 145, 248];
    /// First ChaCha8 output of that stream.
    const PINNED_FIRST_OUTPUT: u64 = 0xbe94_c57b_540d_2eb0;

    #[test]
    fn the_same_seed_and_name_give_the_same_sequence() {
        let (mut a, mut b) = (stream(7, "lidar/ugv"), stream(7, "lidar/ugv"));
        for _ in 0..1000 {
            assert_eq!(a.next_u64(), b.next_u64());
        }
    }

    #[test]
    fn different_names_or_seeds_give_different_streams() {
        let first = |seed, name| stream(seed, name).next_u64();
        let base = first(7, "mocap/drone-1");
        assert_ne!(base, first(7, "mocap/drone-2"));
        assert_ne!(base, first(8, "mocap/drone-1"));
        assert_ne!(first(7, "link/a"), first(7, "link/b"));
        assert_ne!(stream_key(0, ""), stream_key(1, ""));
    }

    #[test]
    fn gauss_markov_has_its_stationary_sigma_and_correlation_time() {
        let mut rng = stream(1, "test/gauss-markov");
        let (sigma, tau, dt) = (0.6, 10.0, 0.2);
        let mut gm = GaussMarkov::new(sigma, tau);
        let n = 200_000;
        let lag = (tau / dt) as usize; // one correlation time
        let xs: Vec<f64> = (0..n).map(|_| gm.step(dt, &mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        let cov = xs
            .iter()
            .zip(&xs[lag..])
            .map(|(a, b)| (a - mean) * (b - mean))
            .sum::<f64>()
            / (n - lag) as f64;
        assert!(
            (var.sqrt() - sigma).abs() < 0.03 * sigma,
            "std {}",
            var.sqrt()
        );
        let rho = cov / var;
        assert!(
            (rho - (-1.0f64).exp()).abs() < 0.04,
            "autocorrelation {rho}"
        );
        assert_eq!(gm.value(), xs.last().copied());
    }
}
