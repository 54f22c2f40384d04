//! Commands and sinks for offline runs and tests: a script of commands at
//! given ticks, and a sink that keeps every sample.

use usm_shm_schema::{ControllerSnapshot, StateSample, StatsSample};

use super::{CommandSource, StateSink};
use crate::loop_body::LoopCommand;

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

/// Keeps every sample and snapshot (offline runs and tests).
#[derive(Debug, Clone, Default)]
pub struct RecordingSink {
    pub samples: Vec<StateSample>,
    pub snapshots: Vec<ControllerSnapshot>,
}

impl StateSink for RecordingSink {
    fn publish(&mut self, sample: &StateSample) {
        self.samples.push(*sample);
    }

    fn publish_snapshot(&mut self, snapshot: &ControllerSnapshot) {
        self.snapshots.push(*snapshot);
    }
}

/// Feeds two sinks (e.g. step metrics and a recording).
pub struct Tee<A: StateSink, B: StateSink>(pub A, pub B);

impl<A: StateSink, B: StateSink> StateSink for Tee<A, B> {
    fn publish(&mut self, sample: &StateSample) {
        self.0.publish(sample);
        self.1.publish(sample);
    }

    fn publish_snapshot(&mut self, snapshot: &ControllerSnapshot) {
        self.0.publish_snapshot(snapshot);
        self.1.publish_snapshot(snapshot);
    }

    fn publish_stats(&mut self, stats: &StatsSample) {
        self.0.publish_stats(stats);
        self.1.publish_stats(stats);
    }

    fn dropped(&self) -> u64 {
        self.0.dropped().max(self.1.dropped())
    }
}

/// Throws everything away.
#[derive(Debug, Clone, Copy, Default)]
pub struct NullSink;

impl StateSink for NullSink {
    fn publish(&mut self, _sample: &StateSample) {}
}

/// A sink that may not be there (an optional recording).
impl<S: StateSink> StateSink for Option<S> {
    fn publish(&mut self, sample: &StateSample) {
        if let Some(sink) = self {
            sink.publish(sample);
        }
    }

    fn publish_snapshot(&mut self, snapshot: &ControllerSnapshot) {
        if let Some(sink) = self {
            sink.publish_snapshot(snapshot);
        }
    }

    fn publish_stats(&mut self, stats: &StatsSample) {
        if let Some(sink) = self {
            sink.publish_stats(stats);
        }
    }

    fn dropped(&self) -> u64 {
        self.as_ref().map_or(0, |sink| sink.dropped())
    }
}

/// An offline run straight into an MCAP file (`usmd simulate --record`).
impl StateSink for usm_recording::RecordingSink {
    fn publish(&mut self, sample: &StateSample) {
        self.record_state(sample);
    }

    fn publish_snapshot(&mut self, snapshot: &ControllerSnapshot) {
        self.record_snapshot(snapshot);
    }
}
