//! Acquisition and filtering of the laser scan (§4.1).
//!
//! Each lap of the Sweep v1.0 gives the set W = {M_i}, M_i = (l_i, θ̄_i, H_i):
//! a range [m], a sensor angle (counter-clockwise from x_b, Fig. 2) and a
//! "measurement health" in [0, 254]. The Arduino keeps the points p_k of eq.
//! (12) and sends each one to the Pixhawk in a 6-byte frame ([`encode`]).
//!
//! The link explains most of the paper's ~1.5 s delay: at 115 200 Bd (8N1,
//! 11 520 B/s) a 6-byte frame takes 0.52 ms, so a lap of 360 kept points
//! (2 160 B) takes 0.19 s of a 0.2 s lap, and a Pixhawk that reads the port
//! at 50 Hz falls behind as soon as trees fill the scan.

use std::f64::consts::TAU;

use nalgebra::Vector2;

/// Most returns in one lap: 1° resolution (§4.1: "360 per lap").
pub const MAX_RETURNS_PER_LAP: usize = 360;

/// One measurement M_i = (l_i, θ̄_i, H_i) of the Sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Return {
    /// l_i [m].
    pub range_m: f64,
    /// θ̄_i [rad], counter-clockwise from the body x axis, in [0, 2π) (the
    /// paper writes (0, 2π]; the same directions).
    pub angle_rad: f64,
    /// H_i, 0 (noise) … 254 (most reliable).
    pub health: u8,
}

/// A kept point p_k = (l_k, θ̄_k) of eq. (12).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// l_k [m].
    pub range_m: f64,
    /// θ̄_k [rad] in [0, 2π).
    pub angle_rad: f64,
}

impl Point {
    /// The point in the sensor (= body) frame, x forward, y left [m]: the
    /// (x_k, y_k) of eq. (13)–(14).
    pub fn xy(&self) -> Vector2<f64> {
        let (s, c) = self.angle_rad.sin_cos();
        Vector2::new(self.range_m * c, self.range_m * s)
    }
}

/// The thresholds of eq. (12).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterConfig {
    /// H_s: a point is kept when H_i > H_s.
    pub health_threshold: u8,
    /// l_m [m]: a point is kept when l_m < l_i …
    pub min_range_m: f64,
    /// l_M [m]: … < l_M.
    pub max_range_m: f64,
}

impl Default for FilterConfig {
    /// Table 1: H_s = 150, l_m = 0.4 m, l_M = 5 m.
    fn default() -> Self {
        Self {
            health_threshold: 150,
            min_range_m: 0.4,
            max_range_m: 5.0,
        }
    }
}

/// A rejected [`FilterConfig`].
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum FilterConfigError {
    #[error("need finite ranges with 0 <= l_m < l_M, got l_m = {min} m, l_M = {max} m")]
    Ranges { min: f64, max: f64 },
}

impl FilterConfig {
    /// Checks the range limits (any H_s is valid; H_s ≥ 254 keeps nothing).
    pub fn validate(&self) -> Result<(), FilterConfigError> {
        let (min, max) = (self.min_range_m, self.max_range_m);
        if min.is_finite() && max.is_finite() && min >= 0.0 && min < max {
            Ok(())
        } else {
            Err(FilterConfigError::Ranges { min, max })
        }
    }

    /// Eq. (12): H_i > H_s and l_m < l_i < l_M, all strict. A non-finite range
    /// or angle is never kept.
    pub fn keep(&self, r: &Return) -> bool {
        r.health > self.health_threshold
            && r.range_m > self.min_range_m
            && r.range_m < self.max_range_m
            && r.angle_rad.is_finite()
    }

    /// The kept points of one lap, in scan order, into `out` (cleared first;
    /// angles brought into [0, 2π)). Returns their number. Allocates nothing
    /// once `out` has room for the lap ([`MAX_RETURNS_PER_LAP`]).
    pub fn filter_lap(&self, lap: &[Return], out: &mut Vec<Point>) -> usize {
        out.clear();
        out.extend(lap.iter().filter(|r| self.keep(r)).map(|r| Point {
            range_m: r.range_m,
            angle_rad: normalise_angle(r.angle_rad),
        }));
        out.len()
    }
}

/// An angle in [0, 2π).
fn normalise_angle(angle_rad: f64) -> f64 {
    let a = angle_rad.rem_euclid(TAU);
    // rem_euclid of a tiny negative angle rounds to exactly 2π.
    if a >= TAU { 0.0 } else { a }
}

/// Bytes of one point on the Arduino → Pixhawk link (§4.1: "distance and
/// angle, with a 6-byte format").
pub const POINT_BYTES: usize = 6;
/// The first byte of every frame.
pub const FRAME_SYNC: u8 = 0xA5;
/// The range's unit on the wire [m].
pub const RANGE_LSB_M: f64 = 0.001;
/// The angle's unit on the wire: 0.01° [rad].
pub const ANGLE_LSB_RAD: f64 = TAU / ANGLE_STEPS as f64;
/// Angle codes per turn (0.01° steps).
const ANGLE_STEPS: u16 = 36_000;

/// A point that does not fit a frame.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum EncodeError {
    #[error("non-finite point")]
    NonFinite,
    #[error("range {0} m outside the frame's 0 … 65.535 m")]
    Range(f64),
}

/// A frame that is not a point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    #[error("first byte {0:#04x} is not the sync byte 0xa5")]
    Sync(u8),
    #[error("checksum {got:#04x}, expected {expected:#04x}")]
    Checksum { expected: u8, got: u8 },
    #[error("angle code {0} outside 0 … 35 999")]
    Angle(u16),
}

/// The frame's checksum: the wrapping sum of the four payload bytes.
fn checksum(frame: &[u8]) -> u8 {
    frame[1..5].iter().fold(0u8, |sum, b| sum.wrapping_add(*b))
}

/// One kept point as its 6-byte frame.
///
/// Choice (the paper gives only the size): byte 0 the sync byte 0xA5, bytes
/// 1–2 the range in mm (u16 little-endian: up to 65.5 m, past the Sweep's
/// 40 m; the Sweep itself resolves 1 cm), bytes 3–4 the angle in 0.01° (u16
/// little-endian, 0 … 35 999; the Sweep resolves 1/16°), byte 5 the wrapping
/// sum of bytes 1–4. The health is not sent: eq. (12) has already used it on
/// the Arduino and the paper sends "two parameters … distance and angle". The
/// sync byte and the checksum let the Pixhawk, which cannot always keep up
/// with the stream (§4.1), find the frame boundaries again after a lost byte
/// ([`find_frame`]) and drop corrupted frames.
pub fn encode(point: &Point) -> Result<[u8; POINT_BYTES], EncodeError> {
    if !(point.range_m.is_finite() && point.angle_rad.is_finite()) {
        return Err(EncodeError::NonFinite);
    }
    let range_code = (point.range_m / RANGE_LSB_M).round();
    if !(0.0..=f64::from(u16::MAX)).contains(&range_code) {
        return Err(EncodeError::Range(point.range_m));
    }
    let angle_code =
        ((normalise_angle(point.angle_rad) / ANGLE_LSB_RAD).round() as u16) % ANGLE_STEPS;
    let range = (range_code as u16).to_le_bytes();
    let angle = angle_code.to_le_bytes();
    let mut frame = [FRAME_SYNC, range[0], range[1], angle[0], angle[1], 0];
    frame[5] = checksum(&frame);
    Ok(frame)
}

/// The point of one frame (quantised: range to 1 mm, angle to 0.01°).
pub fn decode(frame: &[u8; POINT_BYTES]) -> Result<Point, DecodeError> {
    if frame[0] != FRAME_SYNC {
        return Err(DecodeError::Sync(frame[0]));
    }
    let expected = checksum(frame);
    if frame[5] != expected {
        return Err(DecodeError::Checksum {
            expected,
            got: frame[5],
        });
    }
    let angle_code = u16::from_le_bytes([frame[3], frame[4]]);
    if angle_code >= ANGLE_STEPS {
        return Err(DecodeError::Angle(angle_code));
    }
    Ok(Point {
        range_m: f64::from(u16::from_le_bytes([frame[1], frame[2]])) * RANGE_LSB_M,
        angle_rad: f64::from(angle_code) * ANGLE_LSB_RAD,
    })
}

/// The offset of the first valid frame in a byte stream, for resynchronising
/// after lost bytes.
pub fn find_frame(stream: &[u8]) -> Option<usize> {
    stream.windows(POINT_BYTES).position(|w| {
        let frame: &[u8; POINT_BYTES] = w.try_into().expect("window of POINT_BYTES");
        decode(frame).is_ok()
    })
}

/// The frame that closes each lap: a range of 0, which eq. (12) never keeps
/// (l_m > 0).
///
/// Choice (the paper does not say how laps are delimited): the Arduino ends
/// every lap's points with it, so the Pixhawk tells a lap without points from
/// a lap still on the wire, and knows when a lap is complete.
pub const END_OF_LAP: [u8; POINT_BYTES] = [FRAME_SYNC, 0, 0, 0, 0, 0];

/// One lap's kept points as the bytes the Arduino writes: their frames, then
/// [`END_OF_LAP`]. Returns the number of bytes appended.
pub fn encode_lap(points: &[Point], out: &mut Vec<u8>) -> Result<usize, EncodeError> {
    let start = out.len();
    for point in points {
        out.extend_from_slice(&encode(point)?);
    }
    out.extend_from_slice(&END_OF_LAP);
    Ok(out.len() - start)
}

/// What [`decode_lap`] found in a lap's bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LapFrames {
    /// Points decoded.
    pub points: usize,
    /// Frames that failed to decode (the decoder resynchronised after each).
    pub corrupt: usize,
    /// The lap's [`END_OF_LAP`] was read.
    pub complete: bool,
}

/// The points of one lap's bytes, appended to `out` (`out` is not cleared),
/// up to its end-of-lap frame; after a bad frame the decoder skips to the
/// next valid one ([`find_frame`]).
pub fn decode_lap(bytes: &[u8], out: &mut Vec<Point>) -> LapFrames {
    let mut found = LapFrames::default();
    let mut at = 0;
    while let Some(frame) = bytes.get(at..at + POINT_BYTES) {
        let frame: &[u8; POINT_BYTES] = frame.try_into().expect("a POINT_BYTES slice");
        match decode(frame) {
            Ok(_) if *frame == END_OF_LAP => {
                found.complete = true;
                break;
            }
            Ok(point) => {
                out.push(point);
                found.points += 1;
                at += POINT_BYTES;
            }
            Err(_) => {
                found.corrupt += 1;
                match find_frame(&bytes[at + 1..]) {
                    Some(offset) => at += 1 + offset,
                    None => break,
                }
            }
        }
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ret(range_m: f64, health: u8) -> Return {
        Return {
            range_m,
            angle_rad: 1.0,
            health,
        }
    }

    #[test]
    fn table_1_defaults_validate() {
        let c = FilterConfig::default();
        assert_eq!(c.health_threshold, 150);
        assert_eq!((c.min_range_m, c.max_range_m), (0.4, 5.0));
        assert_eq!(c.validate(), Ok(()));
        for (min, max) in [
            (-0.1, 5.0),
            (5.0, 5.0),
            (0.4, f64::INFINITY),
            (f64::NAN, 1.0),
        ] {
            let bad = FilterConfig {
                min_range_m: min,
                max_range_m: max,
                ..c
            };
            assert!(bad.validate().is_err(), "{min} {max}");
        }
    }

    #[test]
    fn eq_12_is_strict_at_every_threshold() {
        let c = FilterConfig::default();
        assert!(c.keep(&ret(2.0, 151)));
        assert!(!c.keep(&ret(2.0, 150)), "H_i = H_s is dropped");
        assert!(!c.keep(&ret(2.0, 0)));
        assert!(c.keep(&ret(2.0, 254)));
        assert!(!c.keep(&ret(0.4, 200)), "l_i = l_m is dropped");
        assert!(c.keep(&ret(0.400_001, 200)));
        assert!(!c.keep(&ret(5.0, 200)), "l_i = l_M is dropped");
        assert!(c.keep(&ret(4.999_999, 200)));
        assert!(!c.keep(&ret(0.1, 254)));
        assert!(!c.keep(&ret(40.0, 254)));
        assert!(!c.keep(&ret(f64::NAN, 254)));
        assert!(!c.keep(&Return {
            angle_rad: f64::INFINITY,
            ..ret(2.0, 200)
        }));
    }

    #[test]
    fn filter_lap_keeps_order_and_normalises_angles() {
        let c = FilterConfig::default();
        let lap = [
            Return {
                range_m: 1.0,
                angle_rad: 0.1,
                health: 200,
            },
            Return {
                range_m: 1.0,
                angle_rad: 0.2,
                health: 100,
            },
            Return {
                range_m: 6.0,
                angle_rad: 0.3,
                health: 200,
            },
            Return {
                range_m: 2.0,
                angle_rad: TAU + 0.4,
                health: 200,
            },
            Return {
                range_m: 3.0,
                angle_rad: -1e-20,
                health: 200,
            },
        ];
        let mut out = Vec::with_capacity(MAX_RETURNS_PER_LAP);
        out.push(Point {
            range_m: 9.0,
            angle_rad: 0.0,
        });
        let capacity = out.capacity();
        assert_eq!(c.filter_lap(&lap, &mut out), 3);
        assert_eq!(out.capacity(), capacity);
        assert_eq!(out[0].range_m, 1.0);
        assert_eq!(out[1].range_m, 2.0);
        assert!((out[1].angle_rad - 0.4).abs() < 1e-12);
        assert_eq!(out[2].angle_rad, 0.0);
    }

    #[test]
    fn frames_are_six_bytes_and_round_trip() {
        assert_eq!(POINT_BYTES, 6);
        for (range_m, angle_deg) in [
            (0.401, 0.0),
            (2.0, 1.0),
            (4.999, 359.0),
            (3.1234, 123.45),
            (65.535, 359.99),
            (1.234_4, 359.996),
        ] {
            let p = Point {
                range_m,
                angle_rad: f64::to_radians(angle_deg),
            };
            let frame = encode(&p).unwrap();
            assert_eq!(frame.len(), POINT_BYTES);
            assert_eq!(frame[0], FRAME_SYNC);
            let q = decode(&frame).unwrap();
            assert!((q.range_m - range_m).abs() <= RANGE_LSB_M / 2.0 + 1e-12);
            let angle_error = crate::wrap_angle(q.angle_rad - p.angle_rad);
            assert!(
                angle_error.abs() <= ANGLE_LSB_RAD / 2.0 + 1e-12,
                "{angle_deg}"
            );
            assert!((0.0..TAU).contains(&q.angle_rad));
            // Decoding is exact on the grid: encode(decode(f)) == f.
            assert_eq!(encode(&q).unwrap(), frame);
        }
        // 359.996° rounds to 360.00° and wraps to code 0.
        let wrapped = encode(&Point {
            range_m: 1.0,
            angle_rad: f64::to_radians(359.996),
        })
        .unwrap();
        assert_eq!((wrapped[3], wrapped[4]), (0, 0));
        // Layout: 2.5 m = 2500 mm = 0x09c4, 90° = 9000 = 0x2328.
        let frame = encode(&Point {
            range_m: 2.5,
            angle_rad: f64::to_radians(90.0),
        })
        .unwrap();
        let sum = 0xc4u8
            .wrapping_add(0x09)
            .wrapping_add(0x28)
            .wrapping_add(0x23);
        assert_eq!(frame, [0xa5, 0xc4, 0x09, 0x28, 0x23, sum]);
    }

    #[test]
    fn bad_points_and_frames_are_rejected() {
        let p = |range_m: f64| Point {
            range_m,
            angle_rad: 0.0,
        };
        assert_eq!(encode(&p(-0.01)), Err(EncodeError::Range(-0.01)));
        assert_eq!(encode(&p(65.6)), Err(EncodeError::Range(65.6)));
        assert_eq!(encode(&p(f64::NAN)), Err(EncodeError::NonFinite));
        let frame = encode(&p(2.0)).unwrap();
        let mut bad = frame;
        bad[0] = 0x5a;
        assert_eq!(decode(&bad), Err(DecodeError::Sync(0x5a)));
        let mut bad = frame;
        bad[2] ^= 0x10;
        assert!(matches!(decode(&bad), Err(DecodeError::Checksum { .. })));
        let mut bad = [FRAME_SYNC, 0, 0, 0xa0, 0x8c, 0]; // 36 000
        bad[5] = checksum(&bad);
        assert_eq!(decode(&bad), Err(DecodeError::Angle(36_000)));
    }

    #[test]
    fn a_stream_resynchronises_after_lost_bytes() {
        let a = encode(&Point {
            range_m: 1.5,
            angle_rad: 0.5,
        })
        .unwrap();
        let b = encode(&Point {
            range_m: 3.25,
            angle_rad: 2.5,
        })
        .unwrap();
        // The first frame lost its first two bytes.
        let mut stream = a[2..].to_vec();
        stream.extend_from_slice(&b);
        let at = find_frame(&stream).unwrap();
        assert_eq!(at, 4);
        let frame: [u8; POINT_BYTES] = stream[at..at + POINT_BYTES].try_into().unwrap();
        assert!((decode(&frame).unwrap().range_m - 3.25).abs() < 1e-12);
        assert_eq!(find_frame(&stream[..9]), None);
    }

    #[test]
    fn a_lap_round_trips_through_its_frames_and_ends_with_its_marker() {
        let points: Vec<Point> = (0..7)
            .map(|i| Point {
                range_m: 3.0 + 0.01 * f64::from(i),
                angle_rad: 0.3 + 0.017 * f64::from(i),
            })
            .collect();
        let mut bytes = Vec::new();
        assert_eq!(encode_lap(&points, &mut bytes), Ok(6 * 8));
        assert_eq!(bytes[bytes.len() - POINT_BYTES..], END_OF_LAP);
        let mut decoded = Vec::new();
        let found = decode_lap(&bytes, &mut decoded);
        assert_eq!(
            found,
            LapFrames {
                points: 7,
                corrupt: 0,
                complete: true
            }
        );
        for (a, b) in points.iter().zip(&decoded) {
            assert!((a.range_m - b.range_m).abs() <= RANGE_LSB_M / 2.0);
            assert!((a.angle_rad - b.angle_rad).abs() <= ANGLE_LSB_RAD / 2.0);
        }
        // An empty lap is its marker alone.
        let mut empty = Vec::new();
        assert_eq!(encode_lap(&[], &mut empty), Ok(POINT_BYTES));
        assert!(decode_lap(&empty, &mut decoded).complete);
    }

    #[test]
    fn a_corrupted_frame_is_skipped_and_a_cut_lap_is_incomplete() {
        let points = [2.0, 2.5, 3.0].map(|range_m| Point {
            range_m,
            angle_rad: 1.0,
        });
        let mut bytes = Vec::new();
        encode_lap(&points, &mut bytes).unwrap();
        bytes[POINT_BYTES + 2] ^= 0x40; // the second frame's range
        let mut decoded = Vec::new();
        let found = decode_lap(&bytes, &mut decoded);
        assert_eq!((found.points, found.complete), (2, true));
        assert!(found.corrupt >= 1);
        assert_eq!(decoded[1].range_m, 3.0);
        let mut decoded = Vec::new();
        let cut = decode_lap(&bytes[..2 * POINT_BYTES + 3], &mut decoded);
        assert!(!cut.complete);
    }
}
