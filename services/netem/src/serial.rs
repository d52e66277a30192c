//! A serial line between two boards of one vehicle, timed as the receiving board
//! reads it (lidar-tree-avoidance-sdnlc §4.1: the Arduino Mega sends the kept
//! LiDAR points to the Pixhawk at 115 200 Bd; the Pixhawk, busy with other
//! tasks, reads the port at 50 Hz for at most 50 µs, and the points reach it
//! about 1.5 s late, later with more obstacles).
//!
//! The model, for any onboard serial port:
//!
//! * The wire carries `baud / bits_per_byte` bytes per second (8N1: 10 bits
//!   per byte, 11 520 B/s at 115 200 Bd).
//! * The reader polls every `1 / read_hz` s (phase 0 at sim time 0) and reads
//!   for at most `read_window_s`: each poll takes at most the bytes the line
//!   carries in that window, `read_window_s · baud / bits_per_byte` (0.576 byte
//!   at 50 µs; fractions carry over as a fluid), so the port's throughput is
//!   `read_hz` times that (28.8 B/s, 4.8 six-byte points per second).
//! * A write (one sample, `bytes` long) is delivered at the poll that reads
//!   its last byte, and not before the wire has carried it.
//! * The writer blocks until its previous write has been read (hardware flow
//!   control: the Pixhawk's TELEM ports have RTS/CTS), so a write offered
//!   while the port is still busy is not sent ([`DropCause::PortBusy`]): the
//!   companion board, stuck in its write, misses the LiDAR laps completed
//!   meanwhile and sends the next one after. The delay of a write is then its
//!   own reading time, and grows with its length.

use serde::{Deserialize, Serialize};

use crate::{DropCause, Fate, SampleInfo};

/// One serial port's timing: `[vehicles.serial.PORT]` in a scenario.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct SerialPort {
    /// Line rate [Bd]. Default 115 200 (§5).
    pub baud: f64,
    /// Bits on the wire per data byte. Default 10 (8N1: start, 8 data, stop).
    pub bits_per_byte: f64,
    /// The reader's polls per second [Hz]. Default 50 (§4.1).
    pub read_hz: f64,
    /// Longest a poll reads [s]. Default 50 µs (§4.1).
    pub read_window_s: f64,
}

impl Default for SerialPort {
    fn default() -> Self {
        Self {
            baud: 115_200.0,
            bits_per_byte: 10.0,
            read_hz: 50.0,
            read_window_s: 50e-6,
        }
    }
}

impl SerialPort {
    /// Each invalid field with its problem (empty when valid).
    pub fn validate(&self) -> Vec<(String, String)> {
        let mut problems = Vec::new();
        for (field, value, bound) in [
            ("baud", self.baud, 1e8),
            ("bits_per_byte", self.bits_per_byte, 64.0),
            ("read_hz", self.read_hz, 1e6),
            ("read_window_s", self.read_window_s, 1.0),
        ] {
            if !(value.is_finite() && value > 0.0 && value <= bound) {
                problems.push((
                    field.to_owned(),
                    format!("must be in (0, {bound}], got {value}"),
                ));
            }
        }
        if problems.is_empty() && self.bytes_per_read() < 1e-3 {
            problems.push((
                "read_window_s".to_owned(),
                format!(
                    "a poll reads {} byte: below a thousandth of a byte the port never delivers in a run",
                    self.bytes_per_read()
                ),
            ));
        }
        problems
    }

    /// Bytes per second on the wire.
    pub fn wire_bytes_per_s(&self) -> f64 {
        self.baud / self.bits_per_byte
    }

    /// Bytes one poll takes at most (a window longer than the poll period reads
    /// for the whole period).
    pub fn bytes_per_read(&self) -> f64 {
        self.wire_bytes_per_s() * self.read_window_s.min(1.0 / self.read_hz)
    }

    /// The port's throughput [B/s].
    pub fn bytes_per_s(&self) -> f64 {
        self.bytes_per_read() * self.read_hz
    }

    /// When a write of `bytes` offered at `sent_ns` to an idle port is read in
    /// full (ns of sim time).
    pub fn delivered_ns(&self, sent_ns: u64, bytes: u64) -> u64 {
        if bytes == 0 {
            return sent_ns;
        }
        let period_ns = 1e9 / self.read_hz;
        // The first poll at or after the write, then as many as its bytes need.
        let first_poll = (sent_ns as f64 / period_ns).ceil();
        let polls = (bytes as f64 / self.bytes_per_read() - 1e-9)
            .ceil()
            .max(1.0);
        let read_ns = (first_poll + polls - 1.0) * period_ns;
        // Not before the wire has carried the last byte: the poll after that.
        let on_wire_ns = sent_ns as f64 + bytes as f64 / self.wire_bytes_per_s() * 1e9;
        let wire_poll_ns = (on_wire_ns / period_ns).ceil() * period_ns;
        read_ns.max(wire_poll_ns).min(u64::MAX as f64) as u64
    }
}

/// One serial port as a link model: the writes of one sender, in order.
#[derive(Debug, Clone)]
pub struct SerialLine {
    port: SerialPort,
    /// The poll that reads the last byte of the write in progress.
    busy_until_ns: Option<u64>,
}

impl SerialLine {
    pub fn new(port: SerialPort) -> Self {
        Self {
            port,
            busy_until_ns: None,
        }
    }

    /// The fate of one write (see the [module documentation](self)).
    pub fn decide(&mut self, sample: &SampleInfo) -> Fate {
        if self
            .busy_until_ns
            .is_some_and(|busy_until| sample.sent_ns < busy_until)
        {
            return Fate::Drop(DropCause::PortBusy);
        }
        let at_ns = self.port.delivered_ns(sample.sent_ns, sample.bytes);
        self.busy_until_ns = Some(at_ns);
        Fate::Deliver {
            at_ns,
            duplicate_at_ns: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn write(seq: u64, sent_ns: u64, bytes: u64) -> SampleInfo {
        SampleInfo {
            seq,
            sent_ns,
            bytes,
        }
    }

    fn delay_s(port: &SerialPort, points: u64) -> f64 {
        // A lap of `points` 6-byte frames and its end-of-lap frame, written
        // just after a poll.
        let sent = 1_000 * MS + 1;
        (port.delivered_ns(sent, 6 * (points + 1)) - sent) as f64 * 1e-9
    }

    #[test]
    fn the_papers_port_reads_28_8_bytes_a_second() {
        let port = SerialPort::default();
        assert!(port.validate().is_empty());
        assert!((port.wire_bytes_per_s() - 11_520.0).abs() < 1e-9);
        assert!((port.bytes_per_read() - 0.576).abs() < 1e-12);
        assert!((port.bytes_per_s() - 28.8).abs() < 1e-9);
    }

    #[test]
    fn a_tree_in_view_gives_the_papers_delay_of_about_one_and_a_half_seconds() {
        // A trunk of 0.15–0.25 m radius at 3–5 m subtends 4–10°: 4–10 points
        // of a 1° lap (§4.2).
        let port = SerialPort::default();
        for (points, low, high) in [(5, 1.2, 1.3), (6, 1.4, 1.5), (7, 1.6, 1.7)] {
            let d = delay_s(&port, points);
            assert!((low..high).contains(&d), "{points} points: {d} s");
        }
    }

    #[test]
    fn the_delay_grows_with_the_points_sent() {
        let port = SerialPort::default();
        let delays: Vec<f64> = (0..40).map(|n| delay_s(&port, n)).collect();
        assert!(delays.windows(2).all(|w| w[1] >= w[0]));
        // Twice the points, about twice the delay.
        let ratio = delay_s(&port, 14) / delay_s(&port, 7);
        assert!((1.8..2.0).contains(&ratio), "{ratio}");
    }

    #[test]
    fn a_write_is_delivered_on_a_poll_and_not_before_the_wire_carried_it() {
        // A fast reader (a window as long as the poll period) is wire-bound.
        let port = SerialPort {
            read_window_s: 1.0,
            ..SerialPort::default()
        };
        let sent = 3 * MS;
        let at = port.delivered_ns(sent, 11_520);
        assert_eq!(
            at,
            1_000 * MS + 20 * MS,
            "one second of wire, then the next poll"
        );
        assert_eq!(at % (20 * MS), 0);
        assert_eq!(
            port.delivered_ns(sent, 0),
            sent,
            "an empty write is at once"
        );
    }

    #[test]
    fn a_write_offered_while_the_port_is_busy_is_not_sent() {
        let mut line = SerialLine::new(SerialPort::default());
        let Fate::Deliver { at_ns, .. } = line.decide(&write(0, 0, 48)) else {
            panic!("an idle port sends");
        };
        // The laps of the next second and a half find the writer blocked.
        for (seq, sent) in (1..).zip((200 * MS..at_ns).step_by(200 * MS as usize)) {
            assert_eq!(
                line.decide(&write(seq, sent, 48)),
                Fate::Drop(DropCause::PortBusy)
            );
        }
        assert!(matches!(
            line.decide(&write(99, at_ns, 48)),
            Fate::Deliver { at_ns: next, .. } if next > at_ns
        ));
    }

    #[test]
    fn invalid_ports_name_their_field() {
        let fields = |port: SerialPort| -> Vec<String> {
            port.validate()
                .into_iter()
                .map(|(field, _)| field)
                .collect()
        };
        let nan = SerialPort {
            baud: f64::NAN,
            read_hz: 0.0,
            ..SerialPort::default()
        };
        assert_eq!(fields(nan), ["baud", "read_hz"]);
        let starved = SerialPort {
            read_window_s: 1e-12,
            ..SerialPort::default()
        };
        assert_eq!(fields(starved), ["read_window_s"]);
    }
}
