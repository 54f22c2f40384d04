//! Every supervisor fault on the real loop body and simulated motor, with
//! the encoder rigged to fail as hardware does: the axis trips into Fault
//! with the right code, the drive goes off, a reset leaves Fault for
//! Disabled, and enabling again holds the position.

use usm_control::motor::{MotorParams, SimulatedMotor};
use usm_control::{ControllerConfig, SelfTuningController};
use usm_shm_schema::{FaultCode, Mode, StateSample};
use usmd::backend::{Backend, BackendError, DriveCommand, Reading, SimBackend};
use usmd::loop_body::{LoopBody, LoopCommand, LoopSettings, TickTiming};
use usmd::supervisor::SupervisorConfig;

const PERIOD_NS: u32 = 1_024_000;

/// How the rigged encoder misreports.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Rig {
    Honest,
    /// Stuck at a count: the encoder is disconnected, or the rotor blocked.
    Frozen(i64),
    /// The rotor is jammed but rocks by a count: counts come, nothing gains.
    Jammed(i64),
    /// Adds a constant, as a glitch on the count lines does.
    Offset(i64),
}

struct RiggedEncoder {
    motor: SimBackend,
    rig: Rig,
    reads: u64,
    last_drive: DriveCommand,
}

impl Backend for RiggedEncoder {
    fn name(&self) -> &'static str {
        "rigged"
    }

    fn counts_per_rev(&self) -> u32 {
        self.motor.counts_per_rev()
    }

    fn read(&mut self, elapsed_periods: u32) -> Result<Reading, BackendError> {
        let honest = self.motor.read(elapsed_periods)?.position_counts;
        self.reads += 1;
        let position_counts = match self.rig {
            Rig::Honest => honest,
            Rig::Frozen(at) => at,
            Rig::Jammed(at) => at + (self.reads % 2) as i64,
            Rig::Offset(by) => honest + by,
        };
        Ok(Reading {
            position_counts,
            inputs: Default::default(),
        })
    }

    fn write(&mut self, command: DriveCommand) -> Result<(), BackendError> {
        self.last_drive = command;
        self.motor.write(command)
    }
}

struct Axis {
    body: LoopBody<RiggedEncoder>,
    tick: u64,
    sample: StateSample,
    next_id: u64,
}

impl Axis {
    fn new(supervisor: SupervisorConfig) -> Axis {
        let motor = SimulatedMotor::new(MotorParams::default()).unwrap();
        let backend = RiggedEncoder {
            motor: SimBackend::new(motor, f64::from(PERIOD_NS) * 1e-9),
            rig: Rig::Honest,
            reads: 0,
            last_drive: DriveCommand::OFF,
        };
        let controller = SelfTuningController::new(ControllerConfig::default()).unwrap();
        let settings = LoopSettings {
            supervisor,
            ..LoopSettings::new(PERIOD_NS, true)
        };
        let body = LoopBody::new(backend, controller, settings);
        let mut axis = Axis {
            body,
            tick: 0,
            sample: StateSample::default(),
            next_id: 1,
        };
        axis.run(1);
        axis
    }

    fn command(&mut self, make: impl Fn(u64) -> LoopCommand) {
        self.body.apply(make(self.next_id));
        self.next_id += 1;
    }

    fn step(&mut self, elapsed_periods: u32) {
        self.tick += u64::from(elapsed_periods);
        let timing = TickTiming {
            tick: self.tick,
            timestamp_ns: self.tick * u64::from(PERIOD_NS),
            elapsed_periods,
            wakeup_latency_ns: 0,
            overruns: 0,
        };
        self.body.tick(&timing, &mut self.sample);
    }

    /// Ticks until the axis trips or `ticks` have passed; the tick count if it tripped.
    fn run(&mut self, ticks: u32) -> Option<u32> {
        for done in 0..ticks {
            self.step(1);
            if self.body.mode() == Mode::Fault {
                return Some(done + 1);
            }
        }
        None
    }

    fn rig(&mut self, rig: Rig) {
        self.body_backend_mut().rig = rig;
    }

    fn body_backend_mut(&mut self) -> &mut RiggedEncoder {
        self.body.backend_mut()
    }

    /// Tripped with `fault`, drive off, and a reset brings it back to service.
    fn assert_tripped_and_reset(&mut self, fault: FaultCode) {
        assert_eq!(self.body.mode(), Mode::Fault);
        assert_eq!(self.body.fault(), fault);
        assert_eq!(self.sample.fault_code, fault.code());
        assert_eq!(self.body.backend().last_drive, DriveCommand::OFF);
        assert_eq!(self.sample.phase_deg, 0.0);
        // Latched: it stays in Fault, the drive off, however long it waits.
        self.rig(Rig::Honest);
        self.run(100);
        assert_eq!(self.body.mode(), Mode::Fault);
        assert_eq!(self.body.backend().last_drive, DriveCommand::OFF);
        // Enable is ignored in Fault; reset leaves it for Disabled.
        self.command(|id| LoopCommand::Enable { id });
        assert_eq!(self.body.mode(), Mode::Fault);
        self.command(|id| LoopCommand::Reset { id });
        self.step(1);
        assert_eq!(self.body.mode(), Mode::Disabled);
        assert_eq!(self.body.fault(), FaultCode::None);
        assert!(!self.body.backend().last_drive.enabled);
        self.command(|id| LoopCommand::Enable { id });
        assert_eq!(self.run(500), None, "tripped again after the reset");
        assert_eq!(self.body.mode(), Mode::Enabled);
        assert!(self.body.backend().last_drive.enabled);
    }
}

#[test]
fn a_healthy_axis_never_trips() {
    let mut axis = Axis::new(SupervisorConfig::default());
    for target in [20_000, -20_000, 1000, 0] {
        axis.command(|id| LoopCommand::SetpointAbsolute { id, counts: target });
        assert_eq!(axis.run(10_000), None, "tripped moving to {target}");
    }
}

#[test]
fn leaving_the_soft_limits_trips() {
    let limits = SupervisorConfig {
        min_position_counts: -100,
        max_position_counts: 500,
        ..SupervisorConfig::default()
    };
    let mut axis = Axis::new(limits);
    axis.command(|id| LoopCommand::SetpointAbsolute { id, counts: 500 });
    assert_eq!(axis.run(2000), None);
    // A setpoint past the limit that got through is held at the limit.
    axis.command(|id| LoopCommand::SetpointAbsolute { id, counts: 9000 });
    assert_eq!(axis.sample.setpoint_counts, 500);
    axis.run(1);
    assert_eq!(axis.sample.setpoint_counts, 500);
    // The rotor is pushed past the limit (a load, a slip).
    axis.rig(Rig::Frozen(501));
    assert_eq!(axis.run(2), Some(1));
    axis.assert_tripped_and_reset(FaultCode::SoftLimit);
}

#[test]
fn a_jammed_rotor_is_a_following_error() {
    let mut axis = Axis::new(SupervisorConfig::default());
    axis.command(|id| LoopCommand::SetpointAbsolute { id, counts: 30_000 });
    assert_eq!(axis.run(200), None);
    let at = axis.sample.position_counts;
    axis.rig(Rig::Jammed(at));
    let ticks = axis.run(2000).expect("following error");
    // 500 ms at full drive without gain, plus the ticks to saturate.
    assert!((480..=560).contains(&ticks), "{ticks} ticks");
    axis.assert_tripped_and_reset(FaultCode::FollowingError);
}

#[test]
fn no_counts_while_driven_hard_is_an_encoder_stall() {
    let mut axis = Axis::new(SupervisorConfig::default());
    axis.command(|id| LoopCommand::SetpointAbsolute { id, counts: 30_000 });
    assert_eq!(axis.run(200), None);
    let at = axis.sample.position_counts;
    axis.rig(Rig::Frozen(at));
    let ticks = axis.run(2000).expect("encoder stall");
    // 300 ms at the default 1.024 ms period is 292 ticks.
    assert!((290..=300).contains(&ticks), "{ticks} ticks");
    axis.assert_tripped_and_reset(FaultCode::EncoderStalled);
}

#[test]
fn holding_still_inside_the_dead_zone_is_not_a_stall() {
    let mut axis = Axis::new(SupervisorConfig::default());
    axis.command(|id| LoopCommand::SetpointAbsolute { id, counts: 1000 });
    assert_eq!(axis.run(500), None);
    // Settled: no counts for many seconds, at a small phase.
    assert_eq!(axis.run(20_000), None);
}

#[test]
fn an_impossible_jump_trips_even_when_disabled() {
    let mut axis = Axis::new(SupervisorConfig::default());
    axis.command(|id| LoopCommand::Disable { id });
    axis.run(10);
    axis.rig(Rig::Offset(5000));
    assert_eq!(axis.run(2), Some(1));
    axis.assert_tripped_and_reset(FaultCode::EncoderJump);
}

#[test]
fn a_long_stall_of_the_loop_trips() {
    let mut axis = Axis::new(SupervisorConfig::default());
    axis.step(50);
    assert_eq!(
        axis.body.mode(),
        Mode::Enabled,
        "50 missed periods are tolerated"
    );
    axis.step(101);
    axis.assert_tripped_and_reset(FaultCode::Overruns);
}

#[test]
fn the_first_fault_stays_latched() {
    let mut axis = Axis::new(SupervisorConfig::default());
    axis.step(101);
    assert_eq!(axis.body.fault(), FaultCode::Overruns);
    axis.rig(Rig::Offset(50_000));
    axis.run(3);
    assert_eq!(axis.body.fault(), FaultCode::Overruns);
}
