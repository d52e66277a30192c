//! The onboard end of a ground station's command link (ugv-uav-path-following-landing
//! Fig. 5: the station computes both vehicles' commands and sends them over the
//! lab's Wi-Fi every control period).
//!
//! A vehicle acts on the newest command while it is fresh (the [`CommandAgeGate`]:
//! a late, duplicated or replayed command is never acted upon). Without a fresh
//! command it holds — the Bebop's autopilot hovers, the Pioneer stops — and after
//! the [`DatalinkFailsafe`]'s loss timeout and hold it lands (PX4 `NAV_DLL_ACT` =
//! Land; a ground robot just stays stopped). A fresh command during the hold
//! resumes; a landing begun is kept, as PX4 keeps it.

use nalgebra::Vector4;

use crate::failsafe::{
    CommandAgeGate, CommandAgeGateConfig, DatalinkFailsafe, DatalinkFailsafeConfig, DatalinkMode,
    FailsafeConfigError, StaleReason,
};

/// [`StationLink`] settings.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StationLinkConfig {
    /// Oldest command acted upon.
    pub command_age: CommandAgeGateConfig,
    /// Silence before holding, then landing.
    pub datalink: DatalinkFailsafeConfig,
}

/// What the vehicle does this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LinkAction {
    /// Act on the newest fresh command.
    Apply(Vector4<f64>),
    /// No fresh command: hover or stop.
    Hold,
    /// The link stayed silent past the hold: land (a drone) or stay stopped.
    Land,
}

/// A drone's normalised descent input while the datalink failsafe lands it: half
/// the autopilot's vertical range (0.5 m/s on the Bebop 2, PX4's `MPC_LAND_SPEED`
/// default 0.7 m/s being the nearest reference).
pub const LAND_INPUT_UP: f64 = -0.5;

impl LinkAction {
    /// A velocity-autopilot drone's normalised input and whether its autopilot
    /// hovers: the command as sent, a hover, or a descent in hover (the
    /// autopilot holding its horizontal position, as the Bebop's does).
    pub fn drone_input(self) -> (Vector4<f64>, bool) {
        match self {
            Self::Apply(command) => (command, false),
            Self::Hold => (Vector4::zeros(), true),
            Self::Land => (Vector4::new(0.0, 0.0, LAND_INPUT_UP, 0.0), true),
        }
    }

    /// A ground robot's reference: the command, or stopped.
    pub fn ground_reference(self) -> Vector4<f64> {
        match self {
            Self::Apply(command) => command,
            Self::Hold | Self::Land => Vector4::zeros(),
        }
    }
}

/// The command link's state on board.
#[derive(Debug, Clone)]
pub struct StationLink {
    gate: CommandAgeGate,
    datalink: DatalinkFailsafe,
    max_age_ns: u64,
    latest: Option<(u64, Vector4<f64>)>,
}

impl StationLink {
    pub fn new(config: StationLinkConfig) -> Result<Self, FailsafeConfigError> {
        config.command_age.validate()?;
        Ok(Self {
            gate: CommandAgeGate::new(config.command_age)?,
            datalink: DatalinkFailsafe::new(config.datalink)?,
            // Validated above: finite, positive and at most MAX_TIMEOUT_S.
            max_age_ns: (config.command_age.max_age_s * 1e9).round() as u64,
            latest: None,
        })
    }

    /// Offers a received command stamped `stamp_ns`; a stale one is refused with
    /// the reason and changes nothing.
    pub fn offer(
        &mut self,
        now_ns: u64,
        stamp_ns: u64,
        command: Vector4<f64>,
    ) -> Result<(), StaleReason> {
        self.gate.accept(now_ns, stamp_ns)?;
        self.latest = Some((stamp_ns, command));
        Ok(())
    }

    /// What to do at `now_ns`, and whether the datalink failsafe changed mode.
    pub fn update(&mut self, now_ns: u64) -> (LinkAction, Option<DatalinkMode>) {
        let before = self.datalink.mode();
        let mode = self.datalink.update(now_ns, self.gate.last_accepted_ns());
        let changed = (mode != before).then_some(mode);
        let action = match mode {
            DatalinkMode::Land => LinkAction::Land,
            DatalinkMode::Hold => LinkAction::Hold,
            DatalinkMode::Nominal => match self.latest {
                Some((stamp_ns, command)) if now_ns.saturating_sub(stamp_ns) <= self.max_age_ns => {
                    LinkAction::Apply(command)
                }
                _ => LinkAction::Hold,
            },
        };
        (action, changed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn link() -> StationLink {
        StationLink::new(StationLinkConfig {
            command_age: CommandAgeGateConfig {
                max_age_s: 0.5,
                future_tolerance_s: 0.0,
            },
            datalink: DatalinkFailsafeConfig {
                loss_timeout_s: 1.0,
                hold_then_land_s: 2.0,
                recover_from_land: false,
            },
        })
        .unwrap()
    }

    #[test]
    fn a_fresh_command_is_applied_until_it_is_too_old() {
        let mut link = link();
        let u = Vector4::new(0.1, 0.2, 0.3, 0.4);
        link.offer(100 * MS, 100 * MS, u).unwrap();
        assert_eq!(link.update(100 * MS).0, LinkAction::Apply(u));
        assert_eq!(link.update(600 * MS).0, LinkAction::Apply(u));
        assert_eq!(link.update(601 * MS).0, LinkAction::Hold);
    }

    #[test]
    fn silence_holds_then_lands_and_a_landing_is_kept() {
        let mut link = link();
        link.offer(0, 0, Vector4::zeros()).unwrap();
        assert_eq!(
            link.update(1_001 * MS),
            (LinkAction::Hold, Some(DatalinkMode::Hold))
        );
        assert_eq!(
            link.update(3_001 * MS),
            (LinkAction::Land, Some(DatalinkMode::Land))
        );
        link.offer(3_100 * MS, 3_100 * MS, Vector4::repeat(0.5))
            .unwrap();
        assert_eq!(link.update(3_100 * MS), (LinkAction::Land, None));
    }

    #[test]
    fn a_fresh_command_during_the_hold_resumes() {
        let mut link = link();
        link.offer(0, 0, Vector4::zeros()).unwrap();
        link.update(1_500 * MS);
        let u = Vector4::repeat(0.2);
        link.offer(1_600 * MS, 1_600 * MS, u).unwrap();
        assert_eq!(
            link.update(1_600 * MS),
            (LinkAction::Apply(u), Some(DatalinkMode::Nominal))
        );
    }

    #[test]
    fn stale_and_replayed_commands_are_refused() {
        let mut link = link();
        let u = Vector4::repeat(0.2);
        assert!(matches!(
            link.offer(1_000 * MS, 400 * MS, u),
            Err(StaleReason::TooOld { .. })
        ));
        link.offer(1_000 * MS, 900 * MS, u).unwrap();
        assert_eq!(
            link.offer(1_000 * MS, 800 * MS, Vector4::zeros()),
            Err(StaleReason::OlderThanLast {
                behind_ns: 100 * MS
            })
        );
        assert_eq!(link.update(1_000 * MS).0, LinkAction::Apply(u));
    }
}
