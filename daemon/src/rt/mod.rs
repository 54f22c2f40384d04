//! Everything that makes the loop real-time: the one-time setup (memory
//! lock, SCHED_FIFO, CPU pin, stack prefault), the absolute-deadline clock,
//! and the thread that owns the loop and its IPC ports.

pub mod clock;
pub mod pm_qos;
pub mod setup;
pub mod thread;

pub use clock::MonotonicClock;
pub use pm_qos::CpuLatencyGuard;
pub use setup::{RtOptions, RtReport, RtSetupError, prepare_current_thread};
pub use thread::{LoopThread, LoopThreadError, spawn_loop_thread};
