//! Counter-based randomness and the jitter distributions.
//!
//! There is no generator state: every draw is a pure function of (link key, sequence
//! number, purpose), so a decision never depends on how many draws came before it.

use crate::Distribution;

/// splitmix64's increment (the golden ratio in 64-bit fixed point).
const GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

/// splitmix64's output function (Steele, Lea and Flood 2014).
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A link's key: 64-bit FNV-1a over `service`, `sender` and `receiver`, each followed
/// by a 0xff byte (which UTF-8 never contains, so `("ab", "c")` and `("a", "bc")`
/// differ), combined with the run seed through splitmix64. The same in every build
/// and on every platform.
pub fn link_key(seed: u64, service: &str, sender: &str, receiver: &str) -> u64 {
    const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;
    let names = [service, sender, receiver]
        .into_iter()
        .flat_map(|name| name.bytes().chain([0xff]))
        .fold(FNV_OFFSET, |hash, byte| {
            (hash ^ u64::from(byte)).wrapping_mul(FNV_PRIME)
        });
    mix(mix(seed) ^ names)
}

/// What a draw decides: each purpose is a separate stream of a link.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Purpose {
    Loss,
    Transition,
    Duplicate,
    Reorder,
    Jitter,
    DuplicateJitter,
    /// The correlation's starting value (netem starts it at a random value too).
    JitterStart,
}

/// A uniform draw in the open interval (0, 1): element `seq` of the splitmix64
/// sequence whose seed is the hash of (`key`, `purpose`).
pub(crate) fn unit(key: u64, seq: u64, purpose: Purpose) -> f64 {
    let stream = mix(key ^ (purpose as u64 + 1).wrapping_mul(GAMMA));
    let bits = mix(stream.wrapping_add(seq.wrapping_mul(GAMMA)));
    ((bits >> 11) as f64 + 0.5) / (1u64 << 53) as f64
}

/// netem's tables hold 16-bit values in units of σ/8192 (`NETEM_DIST_SCALE`), so no
/// table sample is beyond ±4σ; the analytic versions are clamped alike.
const TABLE_LIMIT: f64 = 4.0;

impl Distribution {
    /// The jitter sample, in units of the jitter, that a uniform `u` in (0, 1) maps
    /// to. Where netem looks `u` up in a table of the inverse CDF (iproute2
    /// `netem/{normal,pareto,paretonormal}.c`), this computes that inverse CDF.
    pub(crate) fn quantile(self, u: f64) -> f64 {
        match self {
            // tabledist() without a table: uniform on [−jitter, +jitter).
            Self::Uniform => 2.0 * u - 1.0,
            Self::Normal => normal_quantile(u).clamp(-TABLE_LIMIT, TABLE_LIMIT),
            Self::Pareto => pareto_quantile(u),
            // paretonormal.c: ".25*normal + .75*pareto", quantile by quantile.
            Self::ParetoNormal => ((normal_quantile(u) + 3.0 * pareto_quantile(u)) / 4.0)
                .clamp(-TABLE_LIMIT, TABLE_LIMIT),
        }
    }
}

/// pareto.c: a Pareto of shape 3 (mean 1.5) shifted to mean 0 and scaled by 4/3, so
/// in `[−2/3, 4]`.
fn pareto_quantile(u: f64) -> f64 {
    (((1.0 - u).powf(-1.0 / 3.0) - 1.5) * 4.0 / 3.0).min(TABLE_LIMIT)
}

/// The standard normal inverse CDF by P. J. Acklam's rational approximation
/// (relative error below 1.2e-9) for `u` in (0, 1).
fn normal_quantile(u: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    const TAIL: f64 = 0.024_25;
    let poly = |coefficients: &[f64], x: f64| coefficients.iter().fold(0.0, |acc, c| acc * x + c);
    let tail = |p: f64| {
        let q = (-2.0 * p.ln()).sqrt();
        poly(&C, q) / (poly(&D, q) * q + 1.0)
    };
    if u < TAIL {
        tail(u)
    } else if u > 1.0 - TAIL {
        -tail(1.0 - u)
    } else {
        let q = u - 0.5;
        let r = q * q;
        poly(&A, r) * q / (poly(&B, r) * r + 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_quantile_matches_known_values() {
        for (u, x) in [
            (0.5, 0.0),
            (0.841_344_746_068_542_9, 1.0),
            (0.975, 1.959_963_984_540_054),
            (0.01, -2.326_347_874_040_841),
            (1e-6, -4.753_424_308_822_899),
        ] {
            assert!(
                (normal_quantile(u) - x).abs() < 1e-8,
                "{u}: {}",
                normal_quantile(u)
            );
            assert!((normal_quantile(1.0 - u) + x).abs() < 1e-8);
        }
    }

    #[test]
    fn pareto_quantile_spans_netem_table_range() {
        assert!((pareto_quantile(1e-12) + 2.0 / 3.0).abs() < 1e-9);
        assert_eq!(pareto_quantile(1.0 - 1e-9), TABLE_LIMIT);
        // The median of Pareto(shape 3) is 2^(1/3).
        let median = (2f64.powf(1.0 / 3.0) - 1.5) * 4.0 / 3.0;
        assert!((pareto_quantile(0.5) - median).abs() < 1e-12);
    }

    #[test]
    fn unit_draws_are_in_the_open_interval_and_streams_differ() {
        let draws: Vec<f64> = (0..1000).map(|s| unit(7, s, Purpose::Loss)).collect();
        assert!(draws.iter().all(|&u| u > 0.0 && u < 1.0));
        let mean = draws.iter().sum::<f64>() / 1000.0;
        assert!((mean - 0.5).abs() < 0.04, "{mean}");
        assert_ne!(unit(7, 3, Purpose::Loss), unit(7, 3, Purpose::Jitter));
        assert_ne!(unit(7, 3, Purpose::Loss), unit(8, 3, Purpose::Loss));
    }
}
