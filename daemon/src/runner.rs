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

use usm_shm_schema::StateSample;

use crate::backend::Backend;
use crate::control::PositionController;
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
        }
    }

    /// One tick: wait → take commands → read/update/write → publish.
    pub fn step(&mut self, status: &LoopStatus) {
        let timing = self.clock.wait_next();
        let woke_ns = self.clock.now_ns();
        while let Some(command) = self.commands.next_command() {
            self.body.apply(command);
        }
        let mut sample = StateSample {
            seq: self.seq,
            samples_dropped: self.sink.dropped(),
            ..StateSample::default()
        };
        self.body.tick(&timing, &mut sample);
        sample.seq = self.seq;
        self.seq += 1;
        let exec_ns = self.clock.now_ns().saturating_sub(woke_ns);
        sample.exec_time_ns = u32::try_from(exec_ns).unwrap_or(u32::MAX);
        self.sink.publish(&sample);
        status.mode.store(sample.mode, Ordering::Relaxed);
        status.ticks.store(timing.tick, Ordering::Relaxed);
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

/// The lock-free queue from the command server: `pop` neither locks nor allocates.
impl CommandSource for rtrb::Consumer<LoopCommand> {
    fn next_command(&mut self) -> Option<LoopCommand> {
        self.pop().ok()
    }
}

/// The loop's end of the hand-off to the publishing thread: a bounded
/// lock-free ring, filled without allocating. When the publisher falls
/// behind and the ring is full, the newest sample is dropped and counted
/// rather than the loop waiting.
pub struct StateQueue {
    producer: rtrb::Producer<StateSample>,
    dropped: u64,
}

impl StateQueue {
    /// A ring of `capacity` samples and the consumer end for the publisher.
    pub fn new(capacity: usize) -> (StateQueue, rtrb::Consumer<StateSample>) {
        let (producer, consumer) = rtrb::RingBuffer::new(capacity);
        (
            StateQueue {
                producer,
                dropped: 0,
            },
            consumer,
        )
    }
}

impl StateSink for StateQueue {
    fn publish(&mut self, sample: &StateSample) {
        if self.producer.push(*sample).is_err() {
            self.dropped += 1;
        }
    }

    fn dropped(&self) -> u64 {
        self.dropped
    }
}

/// A clock that never sleeps: tick k is at k·period. Deterministic.
#[derive(Debug, Clone)]
pub struct VirtualClock {
    period_ns: u64,
    tick: u64,
    started: bool,
}

impl VirtualClock {
    pub fn new(period_ns: u64) -> VirtualClock {
        VirtualClock {
            period_ns,
            tick: 0,
            started: false,
        }
    }
}

impl TickClock for VirtualClock {
    fn wait_next(&mut self) -> TickTiming {
        let elapsed_periods = if self.started {
            self.tick += 1;
            1
        } else {
            self.started = true;
            0
        };
        TickTiming {
            tick: self.tick,
            timestamp_ns: self.tick * self.period_ns,
            elapsed_periods,
            wakeup_latency_ns: 0,
            overruns: 0,
        }
    }

    fn now_ns(&self) -> u64 {
        self.tick * self.period_ns
    }
}

/// Replays the timing of another run, tick by tick: with the same commands
/// and the same motor, the loop body then computes exactly what it computed
/// in that run (how offline runs are checked against the real-time path).
#[derive(Debug, Clone)]
pub struct ReplayClock {
    timings: Vec<TickTiming>,
    next: usize,
    now_ns: u64,
}

impl ReplayClock {
    pub fn new(timings: Vec<TickTiming>) -> ReplayClock {
        ReplayClock {
            timings,
            next: 0,
            now_ns: 0,
        }
    }

    /// The timing of each published sample (the period counts of skipped
    /// deadlines are the gaps in `tick`).
    pub fn timings_of(samples: &[StateSample]) -> Vec<TickTiming> {
        let mut previous: Option<u64> = None;
        samples
            .iter()
            .map(|s| {
                let elapsed = previous.map_or(0, |p| s.tick.saturating_sub(p));
                previous = Some(s.tick);
                TickTiming {
                    tick: s.tick,
                    timestamp_ns: s.timestamp_ns,
                    elapsed_periods: u32::try_from(elapsed).unwrap_or(u32::MAX),
                    wakeup_latency_ns: s.wakeup_latency_ns,
                    overruns: s.overruns,
                }
            })
            .collect()
    }
}

impl TickClock for ReplayClock {
    fn wait_next(&mut self) -> TickTiming {
        let timing = self.timings.get(self.next).copied().unwrap_or_default();
        self.next += 1;
        self.now_ns = timing.timestamp_ns;
        timing
    }

    fn now_ns(&self) -> u64 {
        self.now_ns
    }
}

/// Commands queued up front, each released at its tick (for offline runs and tests).
#[derive(Debug, Clone, Default)]
pub struct ScriptedCommands {
    script: std::collections::VecDeque<(u64, LoopCommand)>,
    tick: u64,
}

impl ScriptedCommands {
    pub fn new(mut script: Vec<(u64, LoopCommand)>) -> ScriptedCommands {
        script.sort_by_key(|(tick, _)| *tick);
        ScriptedCommands {
            script: script.into(),
            tick: 0,
        }
    }
}

impl CommandSource for ScriptedCommands {
    fn next_command(&mut self) -> Option<LoopCommand> {
        match self.script.front() {
            Some(&(at, command)) if at <= self.tick => {
                self.script.pop_front();
                Some(command)
            }
            _ => {
                // No more for this tick: the next call belongs to the next tick.
                self.tick += 1;
                None
            }
        }
    }
}

/// Keeps every sample (offline runs and tests).
#[derive(Debug, Clone, Default)]
pub struct RecordingSink {
    pub samples: Vec<StateSample>,
}

impl StateSink for RecordingSink {
    fn publish(&mut self, sample: &StateSample) {
        self.samples.push(*sample);
    }
}
