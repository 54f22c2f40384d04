//! Referencing: homing, the offset it sets between the encoder's counts and
//! the positions the operator sees, the limit switches that trip the axis,
//! and the escape from a tripped switch. Pure code owned by the loop body;
//! no I/O, no allocation.

mod config;
mod debounce;
mod sequence;

pub use config::{Direction, HomingConfig, HomingConfigError, MethodSetting};
pub use debounce::Debounced;
pub use sequence::{HomingFacts, HomingPlan, HomingSequence, Order, Side, SwitchReading};

use usm_control::AxisInputs;
use usm_shm_schema::homing::switch_bits;
use usm_shm_schema::{FaultCode, HomingFailure, HomingPhase};

/// The axis's reference, its switches and its homing, between ticks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Referencing {
    home: Debounced,
    limit_negative: Debounced,
    limit_positive: Debounced,
    /// The raw switch levels of this tick (limits trip on first contact).
    raw: AxisInputs,
    /// After a trip (or an enable) on a limit: only moves away are taken
    /// until it has released.
    escaping_negative: bool,
    escaping_positive: bool,
    sequence: Option<HomingSequence>,
    /// Operator position − encoder counts.
    offset_counts: i64,
    referenced: bool,
    failure: HomingFailure,
    attempts: u32,
}

impl Referencing {
    pub fn new(debounce_periods: u32) -> Referencing {
        Referencing {
            home: Debounced::new(debounce_periods),
            limit_negative: Debounced::new(debounce_periods),
            limit_positive: Debounced::new(debounce_periods),
            raw: AxisInputs::default(),
            escaping_negative: false,
            escaping_positive: false,
            sequence: None,
            offset_counts: 0,
            referenced: false,
            failure: HomingFailure::None,
            attempts: 0,
        }
    }

    /// Takes this tick's inputs; a limit that has released ends its escape.
    pub fn sense(&mut self, inputs: &AxisInputs, position_counts: i64, elapsed_periods: u32) {
        self.raw = *inputs;
        let switches = inputs.switches;
        self.home
            .update(switches.home, position_counts, elapsed_periods);
        self.limit_negative
            .update(switches.limit_negative, position_counts, elapsed_periods);
        self.limit_positive
            .update(switches.limit_positive, position_counts, elapsed_periods);
        let released = |raw: bool, debounced: &Debounced| !raw && !debounced.pressed();
        if self.escaping_negative && released(switches.limit_negative, &self.limit_negative) {
            self.escaping_negative = false;
        }
        if self.escaping_positive && released(switches.limit_positive, &self.limit_positive) {
            self.escaping_positive = false;
        }
    }

    /// A limit switch pressed that neither homing seeks nor the axis is
    /// escaping from: the fault to trip with, at first contact.
    pub fn limit_trip(&self) -> Option<FaultCode> {
        let sought = self.sequence.and_then(|s| s.sought_limit());
        let switches = self.raw.switches;
        if switches.limit_negative && !self.escaping_negative && sought != Some(Side::Negative) {
            return Some(FaultCode::LimitNegative);
        }
        if switches.limit_positive && !self.escaping_positive && sought != Some(Side::Positive) {
            return Some(FaultCode::LimitPositive);
        }
        None
    }

    /// The drive comes on (enable, or reset after `fault`): a limit that is
    /// pressed, or tripped the axis, is one to escape from.
    pub fn arm_escape(&mut self, fault: FaultCode) {
        let switches = self.raw.switches;
        self.escaping_negative |= switches.limit_negative
            || self.limit_negative.pressed()
            || fault == FaultCode::LimitNegative;
        self.escaping_positive |= switches.limit_positive
            || self.limit_positive.pressed()
            || fault == FaultCode::LimitPositive;
    }

    /// Whether a target (encoder counts) lies towards a limit being escaped.
    pub fn blocks(&self, target_counts: f64, position_counts: i64) -> bool {
        switch_bits::blocks(self.switch_bits(), target_counts, position_counts as f64)
    }

    /// A limit is being escaped: waves and streams, which go both ways, wait.
    pub fn escaping(&self) -> bool {
        switch_bits::escaping(self.switch_bits())
    }

    pub fn homing(&self) -> bool {
        self.sequence.is_some()
    }

    /// Starts homing; the axis is unreferenced until it succeeds.
    pub fn begin(&mut self, plan: HomingPlan, position_counts: i64, reference_idle: bool) -> Order {
        self.referenced = false;
        let facts = self.facts(position_counts, reference_idle);
        let (sequence, order) = HomingSequence::start(plan, &facts);
        self.sequence = sequence;
        if sequence.is_none() {
            return self.finish(plan, order);
        }
        order
    }

    /// One tick of homing, when it is under way.
    pub fn step(&mut self, position_counts: i64, reference_idle: bool) -> Order {
        let facts = self.facts(position_counts, reference_idle);
        let Some(sequence) = self.sequence.as_mut() else {
            return Order::Wait;
        };
        let plan = *sequence.plan();
        let order = sequence.step(&facts);
        self.finish(plan, order)
    }

    /// Ends homing that is under way with `failure`.
    pub fn abort(&mut self, failure: HomingFailure) {
        if self.sequence.is_some() {
            self.sequence = None;
            self.fail(failure);
        }
    }

    /// Ends homing after a trip: a limit hit is the reason, else the fault.
    pub fn abort_on_fault(&mut self, fault: FaultCode) {
        self.abort(match fault {
            FaultCode::LimitNegative => HomingFailure::HitNegativeLimit,
            FaultCode::LimitPositive => HomingFailure::HitPositiveLimit,
            _ => HomingFailure::Fault,
        });
    }

    fn finish(&mut self, plan: HomingPlan, order: Order) -> Order {
        match order {
            Order::Referenced { mark_counts } => {
                self.sequence = None;
                self.offset_counts = plan.offset_counts.saturating_sub(mark_counts);
                self.referenced = true;
                self.failure = HomingFailure::None;
                self.attempts = self.attempts.wrapping_add(1);
            }
            Order::Failed(failure) => {
                self.sequence = None;
                self.fail(failure);
            }
            _ => {}
        }
        order
    }

    fn fail(&mut self, failure: HomingFailure) {
        self.referenced = false;
        self.failure = failure;
        self.attempts = self.attempts.wrapping_add(1);
    }

    fn facts(&self, position_counts: i64, reference_idle: bool) -> HomingFacts {
        let reading = |switch: &Debounced| SwitchReading {
            pressed: switch.pressed(),
            edge_counts: switch.edge_counts(),
        };
        HomingFacts {
            position_counts,
            index_events: self.raw.index_events,
            index_position_counts: self.raw.index_position_counts,
            home: reading(&self.home),
            limit_negative: reading(&self.limit_negative),
            limit_positive: reading(&self.limit_positive),
            reference_idle,
        }
    }

    /// Operator position − encoder counts.
    pub fn offset_counts(&self) -> i64 {
        self.offset_counts
    }

    /// Encoder counts → the position the operator sees.
    pub fn to_operator(&self, counts: i64) -> i64 {
        counts.saturating_add(self.offset_counts)
    }

    /// The position the operator gave → encoder counts.
    pub fn to_encoder(&self, counts: i64) -> i64 {
        counts.saturating_sub(self.offset_counts)
    }

    pub fn referenced(&self) -> bool {
        self.referenced
    }

    pub fn phase(&self) -> HomingPhase {
        self.sequence.map_or(HomingPhase::Idle, |s| s.phase())
    }

    pub fn failure(&self) -> HomingFailure {
        self.failure
    }

    pub fn attempts(&self) -> u32 {
        self.attempts
    }

    /// The [`switch_bits`] of the state sample.
    pub fn switch_bits(&self) -> u32 {
        let bit = |on: bool, bit: u32| if on { bit } else { 0 };
        bit(self.limit_negative.pressed(), switch_bits::LIMIT_NEGATIVE)
            | bit(self.limit_positive.pressed(), switch_bits::LIMIT_POSITIVE)
            | bit(self.home.pressed(), switch_bits::HOME)
            | bit(self.escaping_negative, switch_bits::ESCAPING_NEGATIVE)
            | bit(self.escaping_positive, switch_bits::ESCAPING_POSITIVE)
    }
}
