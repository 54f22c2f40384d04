//! What an axis's reference marks and switches say on one tick: the index
//! latch and the limit and home switches. The type below both the simulated
//! motor's sensors and the backends that read real ones.

/// The reference inputs as read at the start of a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct AxisInputs {
    /// Index pulses seen since the backend opened, wrapping; a change means
    /// `index_position_counts` latched a new pulse.
    pub index_events: u32,
    /// The encoder count latched at the last index pulse, in the same
    /// unwrapped counts as the position.
    pub index_position_counts: i64,
    pub switches: Switches,
}

/// Switch levels, true = asserted (the switch is pressed), as read: not
/// debounced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Switches {
    pub limit_negative: bool,
    pub limit_positive: bool,
    pub home: bool,
}
