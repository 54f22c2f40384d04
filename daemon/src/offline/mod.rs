//! Offline runs: the real loop body and runner on the virtual clock, as fast
//! as the CPU allows and bit-for-bit repeatable, with the step-response,
//! move and tracking figures every report uses. `usmd simulate` and
//! `usmd reproduce` are thin command lines over this.

pub mod metrics;
pub mod profiled;
pub mod scenario;
pub mod simulated;
pub mod tracking;

pub use metrics::{SETTLE_BAND_COUNTS, StepMetrics, StepObserver, StepSeries};
pub use profiled::{MoveMetrics, MoveObserver, MoveRun, SPEED_WINDOW_S, run_move_into};
pub use scenario::{
    ScenarioError, StepRun, VirtualRunner, run_observed, run_script, run_step, run_step_averaged,
    run_step_into, virtual_runner,
};
pub use simulated::{SimulatedLoopError, simulated_loop, simulated_loop_with};
pub use tracking::{TrackRun, TrackingMetrics, TrackingObserver, run_track_into, track_ticks};
