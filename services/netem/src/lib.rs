//! tc-netem-style models of the lab's directed links, for the fault layer.
//!
//! Sans-IO: a [`NetemLink`] turns the facts of each sample a link carries (sequence
//! number, send time, size) into its [`Fate`] (dropped, or delivered at a sim time,
//! possibly twice), following tc-netem(8) where netem has the feature. It keeps no
//! clock, does no IO and draws no global randomness: every random draw is a pure
//! function of the link's key (see [`link_key`]), the sequence number and the draw's
//! purpose, so one seed gives one run.
//!
//! [`SerialLine`] times an onboard serial port ([`SerialPort`]) as its reader reads
//! it.
//!
//! [`LinkProfile`] is the scenario file's `[network.profiles.NAME]` table and
//! [`LinkRule`] assigns a profile to links over a window of sim time.

mod link;
mod profile;
mod random;
mod rule;
mod serial;

pub use link::{DropCause, Fate, HOLD_UNTIL_UP, NetemLink, SampleInfo};
pub use profile::{
    Delay, Distribution, Duplicate, LinkProfile, Loss, Order, Outage, OutageMode, Rate, Reorder,
};
pub use random::link_key;
pub use rule::{LinkRule, Pattern};
pub use serial::{SerialLine, SerialPort};
