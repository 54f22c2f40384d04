//! Homing on the wire: the method a `home` command asks for, the phase the
//! loop's homing is in, and why an attempt failed, each as a `u32` code in
//! the request, the state sample and the events.

use crate::wire::wire_enum;

wire_enum! {
    /// How the axis finds its reference mark (`usmctl home --method`).
    pub enum HomingMethod {
        /// The encoder's index pulse, latched by the hardware.
        Index = 1,
        /// The edge of the home switch (pressed on its positive side).
        HomeSwitch = 2,
        /// The edge of the negative limit switch.
        LimitNegative = 3,
        /// The edge of the positive limit switch.
        LimitPositive = 4,
        /// Where the axis stands now.
        Here = 5,
    }
}

impl HomingMethod {
    /// The name `usmctl home --method` takes.
    pub fn name(self) -> &'static str {
        match self {
            HomingMethod::Index => "index",
            HomingMethod::HomeSwitch => "home-switch",
            HomingMethod::LimitNegative => "limit-negative",
            HomingMethod::LimitPositive => "limit-positive",
            HomingMethod::Here => "here",
        }
    }

    pub fn from_name(name: &str) -> Option<HomingMethod> {
        HomingMethod::ALL.iter().copied().find(|m| m.name() == name)
    }

    /// The names, for error messages.
    pub const NAMES: &'static str = "index, home-switch, limit-negative, limit-positive, here";
}

wire_enum! {
    /// What the loop's homing is doing, as published in `StateSample::homing`.
    pub enum HomingPhase {
        Idle = 0,
        /// Moving towards the mark at the search speed.
        Searching = 1,
        /// Coming to rest after the search found the mark (or a switch).
        Stopping = 2,
        /// Moving off the switch at the latch speed until it releases.
        BackingOff = 3,
        /// Moving to the mark just latched (the index method).
        Returning = 4,
    }
}

impl HomingPhase {
    pub fn name(self) -> &'static str {
        match self {
            HomingPhase::Idle => "idle",
            HomingPhase::Searching => "searching",
            HomingPhase::Stopping => "stopping",
            HomingPhase::BackingOff => "backing off",
            HomingPhase::Returning => "returning to the mark",
        }
    }
}

wire_enum! {
    /// Why the last homing attempt failed (`StateSample::homing_failure`).
    pub enum HomingFailure {
        /// The last attempt succeeded, or there was none.
        None = 0,
        /// The drive was disabled during homing.
        Disabled = 1,
        /// A fault tripped the axis during homing.
        Fault = 2,
        /// A `stop` ended homing.
        Stopped = 3,
        /// No index pulse within `[homing] search_range_deg` of travel.
        NoIndex = 4,
        /// The switch sought was not pressed within the search range.
        NoSwitch = 5,
        /// The negative limit switch was hit while searching for another mark.
        HitNegativeLimit = 6,
        /// The positive limit switch was hit while searching for another mark.
        HitPositiveLimit = 7,
        /// Backing off, the switch did not release within the search range.
        SwitchStuck = 8,
    }
}

impl HomingFailure {
    /// The words an operator sees; the axis is unreferenced after each.
    pub fn describe(self) -> &'static str {
        match self {
            HomingFailure::None => "no failure",
            HomingFailure::Disabled => "homing was interrupted: the drive was disabled",
            HomingFailure::Fault => "homing was interrupted: the axis tripped into a fault",
            HomingFailure::Stopped => "homing was interrupted by a stop command",
            HomingFailure::NoIndex => {
                "no index pulse within [homing] search_range_deg of travel (index not wired, or the range too short?)"
            }
            HomingFailure::NoSwitch => {
                "the switch was not reached within [homing] search_range_deg of travel"
            }
            HomingFailure::HitNegativeLimit => {
                "the negative limit switch was hit before the mark was found (the search came from the wrong side: check [homing] direction and the method)"
            }
            HomingFailure::HitPositiveLimit => {
                "the positive limit switch was hit before the mark was found (the search came from the wrong side: check [homing] direction and the method)"
            }
            HomingFailure::SwitchStuck => {
                "backing off, the switch did not release within [homing] search_range_deg (switch stuck or miswired?)"
            }
        }
    }
}

/// Bits of `StateSample::switches`: the debounced switch levels (1 =
/// pressed) and the limits the axis is escaping from after a trip.
pub mod switch_bits {
    pub const LIMIT_NEGATIVE: u32 = 1 << 0;
    pub const LIMIT_POSITIVE: u32 = 1 << 1;
    pub const HOME: u32 = 1 << 2;
    /// After a trip at the negative limit: only moves towards positive are taken.
    pub const ESCAPING_NEGATIVE: u32 = 1 << 3;
    pub const ESCAPING_POSITIVE: u32 = 1 << 4;

    /// A limit is being escaped: waves and streams, which go both ways, wait.
    pub fn escaping(bits: u32) -> bool {
        bits & (ESCAPING_NEGATIVE | ESCAPING_POSITIVE) != 0
    }

    /// A target lies towards a limit being escaped (either side's counts,
    /// as long as target and position are in the same ones).
    pub fn blocks(bits: u32, target_counts: f64, position_counts: f64) -> bool {
        (bits & ESCAPING_NEGATIVE != 0 && target_counts < position_counts)
            || (bits & ESCAPING_POSITIVE != 0 && target_counts > position_counts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_codes_round_trip() {
        for &method in HomingMethod::ALL {
            assert_eq!(HomingMethod::from_name(method.name()), Some(method));
            assert!(HomingMethod::NAMES.contains(method.name()));
        }
        for &failure in HomingFailure::ALL {
            assert_eq!(HomingFailure::from_code(failure.code()), Some(failure));
            assert!(!failure.describe().is_empty());
        }
        assert_eq!(HomingPhase::from_code(9), None);
    }
}
