//! The homing sequence as pure code: given what the axis reads each tick,
//! it says where the reference goes next (a search, a stop, a back-off, a
//! return to the mark) and when the mark is found or homing has failed.
//! All positions are the encoder's own counts.

use usm_control::motion::MotionLimits;
use usm_shm_schema::{HomingFailure, HomingMethod, HomingPhase};

/// One homing, as the command asked for it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HomingPlan {
    pub method: HomingMethod,
    /// The search's profile limits (its velocity is the search speed).
    pub search: MotionLimits,
    /// Backing off a switch: the latch speed.
    pub latch: MotionLimits,
    pub search_range_counts: f64,
    /// +1 or −1: which way the index search goes.
    pub index_direction: f64,
    /// The position the mark has once homed, counts.
    pub offset_counts: i64,
}

/// Which limit switch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Negative,
    Positive,
}

/// A switch's debounced level and where it began.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SwitchReading {
    pub pressed: bool,
    pub edge_counts: i64,
}

/// What the sequence reads each tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct HomingFacts {
    pub position_counts: i64,
    pub index_events: u32,
    pub index_position_counts: i64,
    pub home: SwitchReading,
    pub limit_negative: SwitchReading,
    pub limit_positive: SwitchReading,
    /// The reference is at rest (a move or stop the sequence ordered is over).
    pub reference_idle: bool,
}

/// What the sequence wants done.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Order {
    /// Nothing new this tick.
    Wait,
    MoveTo {
        target_counts: f64,
        limits: MotionLimits,
    },
    Stop {
        limits: MotionLimits,
    },
    /// The mark is at `mark_counts`: the axis is referenced.
    Referenced {
        mark_counts: i64,
    },
    Failed(HomingFailure),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Step {
    /// Index: moving until the index count changes from `events`.
    SearchIndex {
        events: u32,
    },
    /// Index: coming to rest past the mark, then returning to it.
    StopPastIndex {
        mark_counts: i64,
    },
    ReturnToIndex {
        mark_counts: i64,
    },
    /// A switch: moving the way that presses it.
    SearchSwitch,
    /// A switch: pressed, coming to rest before backing off.
    StopOnSwitch,
    /// A switch: moving off it until it releases.
    BackOff,
    /// Released at `mark_counts`: coming to rest.
    StopPastEdge {
        mark_counts: i64,
    },
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HomingSequence {
    plan: HomingPlan,
    step: Step,
}

impl HomingSequence {
    /// Starts homing from `facts`; `Here` is referenced at once.
    pub fn start(plan: HomingPlan, facts: &HomingFacts) -> (Option<HomingSequence>, Order) {
        let position = facts.position_counts as f64;
        let range = plan.search_range_counts;
        let (step, order) = match plan.method {
            HomingMethod::Here => {
                return (
                    None,
                    Order::Referenced {
                        mark_counts: facts.position_counts,
                    },
                );
            }
            HomingMethod::Index => (
                Step::SearchIndex {
                    events: facts.index_events,
                },
                Order::MoveTo {
                    target_counts: position + plan.index_direction * range,
                    limits: plan.search,
                },
            ),
            _ => {
                let (pressed, press) = switch_of(&plan, facts);
                if pressed.pressed {
                    (Step::BackOff, back_off(&plan, facts, press))
                } else {
                    (
                        Step::SearchSwitch,
                        Order::MoveTo {
                            target_counts: position + press * range,
                            limits: plan.search,
                        },
                    )
                }
            }
        };
        (Some(HomingSequence { plan, step }), order)
    }

    /// One tick on. A returned `Referenced` or `Failed` ends the sequence.
    pub fn step(&mut self, facts: &HomingFacts) -> Order {
        let plan = self.plan;
        match self.step {
            Step::SearchIndex { events } => {
                if facts.index_events != events {
                    let mark_counts = facts.index_position_counts;
                    self.step = Step::StopPastIndex { mark_counts };
                    Order::Stop {
                        limits: plan.search,
                    }
                } else if facts.reference_idle {
                    Order::Failed(HomingFailure::NoIndex)
                } else {
                    Order::Wait
                }
            }
            Step::StopPastIndex { mark_counts } if facts.reference_idle => {
                self.step = Step::ReturnToIndex { mark_counts };
                Order::MoveTo {
                    target_counts: mark_counts as f64,
                    limits: plan.search,
                }
            }
            Step::ReturnToIndex { mark_counts } if facts.reference_idle => {
                Order::Referenced { mark_counts }
            }
            Step::SearchSwitch => {
                let (switch, _) = switch_of(&plan, facts);
                if switch.pressed {
                    self.step = Step::StopOnSwitch;
                    Order::Stop {
                        limits: plan.search,
                    }
                } else if facts.reference_idle {
                    Order::Failed(HomingFailure::NoSwitch)
                } else {
                    Order::Wait
                }
            }
            Step::StopOnSwitch if facts.reference_idle => {
                let (_, press) = switch_of(&plan, facts);
                self.step = Step::BackOff;
                back_off(&plan, facts, press)
            }
            Step::BackOff => {
                let (switch, _) = switch_of(&plan, facts);
                if !switch.pressed {
                    self.step = Step::StopPastEdge {
                        mark_counts: switch.edge_counts,
                    };
                    Order::Stop { limits: plan.latch }
                } else if facts.reference_idle {
                    Order::Failed(HomingFailure::SwitchStuck)
                } else {
                    Order::Wait
                }
            }
            Step::StopPastEdge { mark_counts } if facts.reference_idle => {
                Order::Referenced { mark_counts }
            }
            _ => Order::Wait,
        }
    }

    pub fn phase(&self) -> HomingPhase {
        match self.step {
            Step::SearchIndex { .. } | Step::SearchSwitch => HomingPhase::Searching,
            Step::StopPastIndex { .. } | Step::StopOnSwitch | Step::StopPastEdge { .. } => {
                HomingPhase::Stopping
            }
            Step::BackOff => HomingPhase::BackingOff,
            Step::ReturnToIndex { .. } => HomingPhase::Returning,
        }
    }

    pub fn plan(&self) -> &HomingPlan {
        &self.plan
    }

    /// The limit switch this homing looks for, which must not trip it.
    pub fn sought_limit(&self) -> Option<Side> {
        match self.plan.method {
            HomingMethod::LimitNegative => Some(Side::Negative),
            HomingMethod::LimitPositive => Some(Side::Positive),
            _ => None,
        }
    }
}

/// The switch a switch method homes on, and the sign of the motion that
/// presses it (the home switch is pressed on its positive side).
fn switch_of(plan: &HomingPlan, facts: &HomingFacts) -> (SwitchReading, f64) {
    match plan.method {
        HomingMethod::LimitNegative => (facts.limit_negative, -1.0),
        HomingMethod::LimitPositive => (facts.limit_positive, 1.0),
        _ => (facts.home, 1.0),
    }
}

fn back_off(plan: &HomingPlan, facts: &HomingFacts, press: f64) -> Order {
    Order::MoveTo {
        target_counts: facts.position_counts as f64 - press * plan.search_range_counts,
        limits: plan.latch,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits(velocity: f64) -> MotionLimits {
        MotionLimits {
            velocity_counts_per_s: velocity,
            acceleration_counts_per_s2: 10_000.0,
            jerk_counts_per_s3: None,
        }
    }

    fn plan(method: HomingMethod) -> HomingPlan {
        HomingPlan {
            method,
            search: limits(500.0),
            latch: limits(50.0),
            search_range_counts: 11_000.0,
            index_direction: 1.0,
            offset_counts: 0,
        }
    }

    #[test]
    fn the_index_search_stops_returns_and_references_at_the_latch() {
        let facts = HomingFacts {
            position_counts: 100,
            index_events: 7,
            ..HomingFacts::default()
        };
        let (sequence, order) = HomingSequence::start(plan(HomingMethod::Index), &facts);
        let mut sequence = sequence.unwrap();
        assert!(matches!(order, Order::MoveTo { target_counts, .. } if target_counts == 11_100.0));
        assert_eq!(sequence.step(&facts), Order::Wait);
        let latched = HomingFacts {
            position_counts: 2400,
            index_events: 8,
            index_position_counts: 2345,
            ..facts
        };
        assert!(matches!(sequence.step(&latched), Order::Stop { .. }));
        assert_eq!(sequence.phase(), HomingPhase::Stopping);
        let at_rest = HomingFacts {
            reference_idle: true,
            ..latched
        };
        assert!(
            matches!(sequence.step(&at_rest), Order::MoveTo { target_counts, .. } if target_counts == 2345.0)
        );
        assert_eq!(
            sequence.step(&at_rest),
            Order::Referenced { mark_counts: 2345 }
        );
    }

    #[test]
    fn no_index_within_the_range_fails() {
        let facts = HomingFacts::default();
        let (sequence, _) = HomingSequence::start(plan(HomingMethod::Index), &facts);
        let mut sequence = sequence.unwrap();
        let done = HomingFacts {
            reference_idle: true,
            ..facts
        };
        assert_eq!(sequence.step(&done), Order::Failed(HomingFailure::NoIndex));
    }

    #[test]
    fn a_switch_is_searched_then_backed_off_and_its_release_is_the_mark() {
        let free = HomingFacts::default();
        let (sequence, order) = HomingSequence::start(plan(HomingMethod::LimitNegative), &free);
        let mut sequence = sequence.unwrap();
        assert!(
            matches!(order, Order::MoveTo { target_counts, .. } if target_counts < 0.0),
            "the negative limit is searched moving negative"
        );
        assert_eq!(sequence.sought_limit(), Some(Side::Negative));
        let pressed = HomingFacts {
            position_counts: -5000,
            limit_negative: SwitchReading {
                pressed: true,
                edge_counts: -4990,
            },
            ..free
        };
        assert!(matches!(sequence.step(&pressed), Order::Stop { .. }));
        let rest = HomingFacts {
            reference_idle: true,
            ..pressed
        };
        assert!(
            matches!(sequence.step(&rest), Order::MoveTo { target_counts, limits } if target_counts > -5000.0 && limits.velocity_counts_per_s == 50.0),
            "backs off at the latch speed"
        );
        assert_eq!(sequence.phase(), HomingPhase::BackingOff);
        let released = HomingFacts {
            position_counts: -4980,
            limit_negative: SwitchReading {
                pressed: false,
                edge_counts: -4989,
            },
            ..free
        };
        assert!(matches!(sequence.step(&released), Order::Stop { .. }));
        let rest = HomingFacts {
            reference_idle: true,
            ..released
        };
        assert_eq!(
            sequence.step(&rest),
            Order::Referenced { mark_counts: -4989 }
        );
    }

    #[test]
    fn starting_on_the_home_switch_backs_off_at_once() {
        let on = HomingFacts {
            home: SwitchReading {
                pressed: true,
                edge_counts: 0,
            },
            ..HomingFacts::default()
        };
        let (sequence, order) = HomingSequence::start(plan(HomingMethod::HomeSwitch), &on);
        assert_eq!(sequence.unwrap().phase(), HomingPhase::BackingOff);
        assert!(matches!(order, Order::MoveTo { target_counts, .. } if target_counts < 0.0));
    }

    #[test]
    fn here_is_referenced_at_once() {
        let facts = HomingFacts {
            position_counts: 42,
            ..HomingFacts::default()
        };
        let (sequence, order) = HomingSequence::start(plan(HomingMethod::Here), &facts);
        assert!(sequence.is_none());
        assert_eq!(order, Order::Referenced { mark_counts: 42 });
    }
}
