//! The daemon's edge towards what it publishes: the pure controller's types
//! become shm-schema's wire codes here (the controller crate cannot name
//! shm-schema; the snapshot conversions live in `usm_recording::snapshot`,
//! which re-execution shares).

use usm_control::{ActiveLaw, Law};
use usm_shm_schema::LawCode;

/// The published law of a tick: the controller's own, or the fallback.
pub fn law_code(law: ActiveLaw, in_fallback: bool) -> LawCode {
    match law {
        _ if in_fallback => LawCode::Fallback,
        ActiveLaw::SelfTuning(Law::Eq3) => LawCode::Eq3,
        ActiveLaw::SelfTuning(Law::Strict) => LawCode::Strict,
        ActiveLaw::Pid => LawCode::Pid,
    }
}

#[cfg(test)]
mod tests {
    /// The controller crate keeps its own copies of two published facts.
    #[test]
    fn the_controller_crate_agrees_with_the_schema() {
        use usm_control::motor::{POSITION_LIMIT_COUNTS, USR30_COUNTS_PER_REV};
        assert_eq!(USR30_COUNTS_PER_REV, usm_shm_schema::DEFAULT_COUNTS_PER_REV);
        assert_eq!(
            POSITION_LIMIT_COUNTS,
            usm_shm_schema::position::POSITION_LIMIT_COUNTS
        );
        assert_eq!(usm_control::THETA_CAPACITY, usm_shm_schema::THETA_CAPACITY);
    }
}
