//! The tick sequence around the loop body, generic over where time, commands
//! and published samples come from. The real-time thread and the offline
//! simulator both call [`Runner::step`]; only the clock differs (absolute
//! sleeps on CLOCK_MONOTONIC, or a virtual clock that never sleeps).
//!
//! The real-time loop never touches iceoryx2 itself: iceoryx2 0.10 allocates
//! on every sample loan and makes system calls when subscribers come and go,
//! so the loop hands each sample to the publishing thread through
//! [`StateQueue`].

use core::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};

use usm_shm_schema::{ControllerSnapshot, StateSample, StatsSample};

/// A controller snapshot follows the first tick and then every this many
/// ticks (about a second), so a recording can be re-executed from within a
/// second of its start.
pub const SNAPSHOT_EVERY_TICKS: u32 = 977;

mod clocks;
mod queues;
mod scripted;

pub use clocks::{ReplayClock, VirtualClock};
pub use queues::{StateQueue, StateQueueReceiver};
pub use scripted::{NullSink, RecordingSink, ScriptedCommands, Tee};

use usm_control::PositionController;
use usm_recording::snapshot::to_snapshot;

use crate::backend::Backend;
use crate::loop_body::{LoopBody, LoopCommand, TickTiming};

/// Source of tick deadlines.
pub trait TickClock {
    /// Waits for the next deadline and says how this tick stands.
    fn wait_next(&mut self) -> TickTiming;
    /// The clock's present time, nanoseconds, for execution-time measurement.
    fn now_ns(&self) -> u64;
}

/// Commands validated elsewhere, waiting for the loop.
pub trait CommandSource {
    fn next_command(&mut self) -> Option<LoopCommand>;
}

/// Where each tick's sample goes.
pub trait StateSink {
    fn publish(&mut self, sample: &StateSample);

    /// A controller snapshot, about once a second (none by default).
    fn publish_snapshot(&mut self, _snapshot: &ControllerSnapshot) {}

    /// The loop's timing statistics, about once a second (none by default).
    fn publish_stats(&mut self, _stats: &StatsSample) {}

    /// Samples this sink could not take so far.
    fn dropped(&self) -> u64 {
        0
    }
}

/// What other threads may read about the loop without touching it: plain
/// atomics, written once per tick, no lock.
#[derive(Debug, Default)]
pub struct LoopStatus {
    pub mode: AtomicU32,
    pub ticks: AtomicU64,
    pub stop: AtomicBool,
}

impl LoopStatus {
    pub fn request_stop(&self) {
        self.stop.store(true, Ordering::Release);
    }

    pub fn stop_requested(&self) -> bool {
        self.stop.load(Ordering::Acquire)
    }
}

pub struct Runner<B: Backend, K: PositionController, C: TickClock, Q: CommandSource, S: StateSink> {
    pub body: LoopBody<B, K>,
    pub clock: C,
    pub commands: Q,
    pub sink: S,
    seq: u64,
    ticks_until_snapshot: u32,
    /// Timing since start; copied out once a second, never reset.
    stats: StatsSample,
}

impl<B: Backend, K: PositionController, C: TickClock, Q: CommandSource, S: StateSink>
    Runner<B, K, C, Q, S>
{
    pub fn new(body: LoopBody<B, K>, clock: C, commands: Q, sink: S) -> Self {
        Runner {
            body,
            clock,
            commands,
            sink,
            seq: 0,
            ticks_until_snapshot: 0,
            stats: StatsSample::default(),
        }
    }

    /// The timing statistics so far.
    pub fn stats(&self) -> &StatsSample {
        &self.stats
    }

    /// One tick: wait → take commands → read/update/write → publish.
    /// The first tick takes them after its read instead: that read makes
    /// the place the rotor stands the setpoint, which would overwrite a
    /// target taken before it (a client quick off the mark while usmd
    /// starts), and a relative move counts from that place.
    pub fn step(&mut self, status: &LoopStatus) {
        let timing = self.clock.wait_next();
        let woke_ns = self.clock.now_ns();
        let first = self.seq == 0;
        if !first {
            self.take_commands();
        }
        let mut sample = StateSample {
            seq: self.seq,
            samples_dropped: self.sink.dropped(),
            ..StateSample::default()
        };
        self.body.tick(&timing, &mut sample);
        if first {
            self.take_commands();
        }
        sample.seq = self.seq;
        self.seq += 1;
        let exec_ns = self.clock.now_ns().saturating_sub(woke_ns);
        sample.exec_time_ns = u32::try_from(exec_ns).unwrap_or(u32::MAX);
        self.sink.publish(&sample);
        self.stats
            .record_tick(timing.tick, u64::from(timing.wakeup_latency_ns), exec_ns);
        // Half a second away from the snapshot, so no tick carries both copies.
        if self.ticks_until_snapshot == SNAPSHOT_EVERY_TICKS / 2 {
            self.stats.overruns = timing.overruns;
            self.stats.samples_dropped = self.sink.dropped();
            self.stats.period_ns = sample.period_ns;
            self.sink.publish_stats(&self.stats);
        }
        if self.ticks_until_snapshot == 0 {
            if let Some(state) = self.body.controller().state() {
                let snapshot = to_snapshot(&state, sample.tick, sample.seq);
                self.sink.publish_snapshot(&snapshot);
            }
            self.ticks_until_snapshot = SNAPSHOT_EVERY_TICKS;
        }
        self.ticks_until_snapshot -= 1;
        status.mode.store(sample.mode, Ordering::Relaxed);
        status.ticks.store(timing.tick, Ordering::Relaxed);
    }

    fn take_commands(&mut self) {
        while let Some(command) = self.commands.next_command() {
            // A snapshot after this tick: asked for, or the record of new gains.
            if let LoopCommand::Snapshot { .. } | LoopCommand::Tune { .. } = command {
                self.ticks_until_snapshot = 0;
            }
            self.body.apply(command);
        }
    }

    /// Ticks until another thread asks the loop to stop, then turns the
    /// drive off and publishes one last sample that says so.
    pub fn run_until_stopped(&mut self, status: &LoopStatus) {
        while !status.stop_requested() {
            self.step(status);
        }
        self.shutdown(status);
    }

    /// Drive off, and one last sample that shows it.
    pub fn shutdown(&mut self, status: &LoopStatus) {
        let mut sample = StateSample {
            samples_dropped: self.sink.dropped(),
            ..StateSample::default()
        };
        self.body.shutdown(&mut sample);
        sample.seq = self.seq;
        self.seq += 1;
        self.sink.publish(&sample);
        status.mode.store(sample.mode, Ordering::Relaxed);
    }
}
