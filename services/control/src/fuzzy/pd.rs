//! The fuzzy PD position controller of uav-ugv-leader-follower §3.6: inputs
//! position error `e` and error rate `ė`, 7 sets each, the 49 rules of
//! Table 3.2, one command output, Mamdani min/max with centroid.
//!
//! The thesis shows the sets only graphically (Fig. 3.13); we use the evident
//! uniform partition of each universe into 7 triangles crossing at ½, with
//! shoulders at the edges ([`Variable::uniform`], MATLAB's default layout).
//! The centroid takes [`DEFAULT_CENTROID_RESOLUTION`](super::DEFAULT_CENTROID_RESOLUTION) samples.

use super::{FuzzyConfigError, FuzzySystem, Inference, Variable};

/// Term indices of every variable, negative large to positive large.
pub const NL: usize = 0;
pub const NM: usize = 1;
pub const NS: usize = 2;
pub const Z: usize = 3;
pub const PS: usize = 4;
pub const PM: usize = 5;
pub const PL: usize = 6;

const TERM_NAMES: [&str; 7] = ["NL", "NM", "NS", "Z", "PS", "PM", "PL"];

/// Table 3.2 as printed: `TABLE_3_2[Ė][E]`, the output term.
///
/// The table is antisymmetric (zero diagonal): its command rises with `E` and
/// falls with `Ė`. With `Ė = ė` that is anti-damping under either sign
/// convention, so the evident intent is the rate of eq. 3.9's "velocity
/// error" taken as measured minus desired, `−ė`. [`fuzzy_pd`] takes `ė` and
/// reads the table with its `Ė` axis mirrored (the sets are symmetric), so the
/// command rises with both inputs, like `Kp·e + Kd·ė`.
pub const TABLE_3_2: [[usize; 7]; 7] = [
    [Z, PS, PS, PM, PM, PL, PL],
    [NS, Z, PS, PS, PM, PL, PL],
    [NS, NS, Z, PS, PS, PM, PM],
    [NM, NS, NS, Z, PS, PS, PM],
    [NM, NM, NS, NS, Z, PS, PS],
    [NL, NL, NM, NS, NS, Z, PS],
    [NL, NL, NM, NM, NS, NS, Z],
];

/// Half-widths of the symmetric universes `[−r, r]` of a [`fuzzy_pd`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PdRanges {
    /// Position error, in the axis' unit (m or rad).
    pub error: f64,
    /// Error rate, per second.
    pub error_rate: f64,
    /// Command, in the thesis's controller-command units.
    pub output: f64,
}

impl PdRanges {
    /// The final X- and Y-position controllers (§3.6): error ±0.5, rate ±0.8,
    /// command ±0.6. The thesis tunes Z and yaw controllers too but gives no
    /// ranges for them, so those are the caller's to choose.
    pub const XY: Self = Self {
        error: 0.5,
        error_rate: 0.8,
        output: 0.6,
    };
}

/// The fuzzy PD: inputs `[e, ė]`, output `[command]`. Ranges must be finite
/// and positive.
pub fn fuzzy_pd(ranges: PdRanges) -> Result<FuzzySystem, FuzzyConfigError> {
    let uniform = |name, r: f64| Variable::uniform(name, -r, r, &TERM_NAMES);
    let mut rules = [0; 49];
    for (e, row) in rules.chunks_exact_mut(7).enumerate() {
        for (rate, term) in row.iter_mut().enumerate() {
            *term = TABLE_3_2[PL - rate][e];
        }
    }
    FuzzySystem::builder(Inference::MAMDANI_CENTROID)
        .input(uniform("error", ranges.error))
        .input(uniform("error_rate", ranges.error_rate))
        .output(uniform("command", ranges.output))
        .rule_table(&[0, 1], 0, &rules)
        .build()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn command(pd: &mut FuzzySystem, error: f64, rate: f64) -> f64 {
        let mut output = [0.0];
        pd.evaluate(&[error, rate], &mut output).unwrap();
        output[0]
    }

    #[test]
    fn table_3_2_is_antisymmetric() {
        for (rate, row) in TABLE_3_2.iter().enumerate() {
            for (error, &term) in row.iter().enumerate() {
                assert_eq!(term, PL - TABLE_3_2[error][rate]);
            }
        }
    }

    #[test]
    fn the_controller_has_49_rules_and_is_odd() {
        let mut pd = fuzzy_pd(PdRanges::XY).unwrap();
        assert_eq!(pd.rules().len(), 49);
        assert!(command(&mut pd, 0.0, 0.0).abs() < 1e-12);
        for (error, rate) in [(0.1, 0.0), (0.0, 0.3), (0.37, -0.21), (0.5, 0.8)] {
            let positive = command(&mut pd, error, rate);
            assert!((positive + command(&mut pd, -error, -rate)).abs() < 1e-12);
        }
    }

    #[test]
    fn command_rises_with_error_and_error_rate() {
        let mut pd = fuzzy_pd(PdRanges::XY).unwrap();
        assert!(command(&mut pd, 0.2, 0.0) > 0.0);
        assert!(command(&mut pd, 0.0, 0.3) > 0.0);
        // Full error and full rate: PL, whose half triangle has its centroid
        // one third of a set width inside the edge.
        let saturated = command(&mut pd, 0.5, 0.8);
        assert!((saturated - (0.6 - 0.2 / 3.0)).abs() < 1e-6, "{saturated}");
        // A large error met by a fast closing rate commands little.
        assert!(command(&mut pd, 0.5, -0.8).abs() < 1e-12);
    }

    #[test]
    fn it_stabilises_a_double_integrator() {
        // ẍ = k·u towards x = 0.3 from rest at 0, error rate ė = −ẋ.
        const DT: f64 = 0.01;
        const GAIN: f64 = 5.0;
        let mut pd = fuzzy_pd(PdRanges::XY).unwrap();
        let (target, mut x, mut v) = (0.3, 0.0, 0.0);
        for _ in 0..2000 {
            let u = command(&mut pd, target - x, -v);
            v += GAIN * u * DT;
            x += v * DT;
        }
        assert!(
            (x - target).abs() < 1e-3 && v.abs() < 1e-3,
            "x = {x}, v = {v}"
        );
    }

    #[test]
    fn invalid_ranges_are_rejected() {
        let ranges = PdRanges {
            error: 0.0,
            ..PdRanges::XY
        };
        assert_eq!(
            fuzzy_pd(ranges).err(),
            Some(FuzzyConfigError::InvalidUniverse("error"))
        );
    }
}
