//! Commands and sinks for offline runs and tests: a script of commands at
//! given ticks, and a sink that keeps every sample.

use usm_shm_schema::StateSample;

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
