//! An axis on the virtual clock for the homing tests: the loop body on a
//! backend, commands validated as the daemon's command server does (from
//! the newest state sample), ticks counted, no threads and no time.

use usm_control::{ControllerConfig, SelfTuningController};
use usm_shm_schema::{CommandRequest, HomingMethod, HomingPhase, Mode, RejectReason, StateSample};
use usmd::backend::Backend;
use usmd::commands::{AxisView, CommandRules, HomingRules, Refusal};
use usmd::homing::HomingConfig;
use usmd::loop_body::{LoopBody, LoopSettings, TickTiming};
use usmd::motion_config::MotionConfig;
use usmd::supervisor::SupervisorConfig;

pub const PERIOD_NS: u32 = 1_024_000;

pub struct Axis<B: Backend> {
    pub body: LoopBody<B>,
    rules: CommandRules,
    pub sample: StateSample,
    tick: u64,
    next_id: u64,
}

/// The fastest homing the default `[motion]` takes, so the tests run short.
pub fn quick_homing() -> HomingConfig {
    HomingConfig {
        search_velocity_deg_per_s: 100.0,
        latch_velocity_deg_per_s: 2.0,
        ..HomingConfig::default()
    }
}

impl<B: Backend> Axis<B> {
    /// Enabled from the first tick; `required`: absolute targets wait for homing.
    pub fn new(backend: B, homing: HomingConfig, required: bool) -> Axis<B> {
        Axis::with_supervisor(backend, homing, required, SupervisorConfig::default())
    }

    /// As [`Axis::new`], with these soft limits and trips.
    pub fn with_supervisor(
        backend: B,
        homing: HomingConfig,
        required: bool,
        supervisor: SupervisorConfig,
    ) -> Axis<B> {
        let counts_per_rev = backend.counts_per_rev();
        let available = backend.has_reference_inputs();
        let mut settings = LoopSettings::new(PERIOD_NS, true);
        settings.debounce_periods = homing.debounce_periods(u64::from(PERIOD_NS));
        settings.supervisor = supervisor;
        let controller =
            SelfTuningController::new(ControllerConfig::default()).expect("the defaults are valid");
        let rules = CommandRules::new(counts_per_rev, &supervisor, &MotionConfig::default())
            .with_homing(HomingRules {
                config: homing,
                required,
                available,
            });
        let mut axis = Axis {
            body: LoopBody::new(backend, controller, settings),
            rules,
            sample: StateSample::default(),
            tick: 0,
            next_id: 1,
        };
        axis.tick();
        axis
    }

    pub fn tick(&mut self) -> StateSample {
        let timing = TickTiming {
            tick: self.tick,
            timestamp_ns: self.tick * u64::from(PERIOD_NS),
            elapsed_periods: u32::from(self.tick > 0),
            ..TickTiming::default()
        };
        self.body.tick(&timing, &mut self.sample);
        self.tick += 1;
        self.sample
    }

    /// Validates `request` against the newest sample, as the command
    /// server does, and hands it to the loop.
    pub fn send(&mut self, request: CommandRequest) -> Result<(), RejectReason> {
        let mode = self.sample.mode().unwrap_or(Mode::Fault);
        let view = AxisView::from_sample(&self.sample);
        let command = self
            .rules
            .validate_on(
                &request,
                mode,
                self.sample.setpoint_counts,
                &view,
                self.next_id,
            )
            .map_err(|refusal| match refusal {
                Refusal::Reason(reason) => reason,
                Refusal::OutsideLimits { .. } => RejectReason::OutsideLimits,
                Refusal::AboveLimit { reason, .. } => reason,
            })?;
        self.next_id += 1;
        self.body.apply(command);
        Ok(())
    }

    /// Ticks until `done` holds (true) or `max_ticks` pass (false).
    pub fn run_until(
        &mut self,
        max_ticks: u64,
        mut done: impl FnMut(&StateSample) -> bool,
    ) -> bool {
        for _ in 0..max_ticks {
            if done(&self.tick()) {
                return true;
            }
        }
        false
    }

    /// Homes by `method` and ticks until the attempt has ended.
    pub fn home(&mut self, method: HomingMethod) -> StateSample {
        let before = self.sample.homing_attempts;
        self.send(CommandRequest::home(Some(method), None))
            .expect("homing is accepted");
        let ended = self.run_until(200_000, |s| {
            s.homing_attempts != before && s.homing() == Some(HomingPhase::Idle)
        });
        assert!(ended, "homing did not end: {:?}", self.sample);
        self.sample
    }

    /// A profiled move (operator counts) and the ticks until it is on target.
    pub fn move_to(&mut self, target_counts: i64) -> Result<StateSample, RejectReason> {
        self.move_and_settle(usm_shm_schema::CommandKind::MoveAbsolute, target_counts)
    }

    pub fn move_by(&mut self, delta_counts: i64) -> Result<StateSample, RejectReason> {
        self.move_and_settle(usm_shm_schema::CommandKind::MoveRelative, delta_counts)
    }

    fn move_and_settle(
        &mut self,
        kind: usm_shm_schema::CommandKind,
        counts: i64,
    ) -> Result<StateSample, RejectReason> {
        let request =
            CommandRequest::new(kind, counts as f64, usm_shm_schema::PositionUnit::Counts);
        self.send(request)?;
        self.tick();
        let arrived = self.run_until(100_000, |s| s.is_on_target() || s.mode != 1);
        assert!(arrived, "the move did not end: {:?}", self.sample);
        Ok(self.sample)
    }
}
