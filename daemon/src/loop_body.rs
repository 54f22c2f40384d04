//! One control tick, the same code for the real-time loop and for the
//! virtual clock: read the encoder → controller → supervisor → write the
//! drive → fill the state sample. Nothing here knows about clocks, threads
//! or IPC; the runner passes the timing in and publishes what comes out.

use usm_shm_schema::{FaultCode, HomingFailure, HomingMethod, Mode, StateSample};

use usm_control::motion::{
    MeasuredMotion, Motion, MotionLimits, OnTarget, Reference, StreamPoint, Waveform,
};

use usm_control::{
    Along, ControllerConfigError, FixedGainLaw, Health, LiveSettings, PositionController,
    SelfTuningController,
};

use crate::backend::{Backend, DriveCommand};
use crate::config::Config;
use crate::homing::{HomingPlan, Order, Referencing};
use crate::points::PointQueue;
use crate::published::law_code;
use crate::supervisor::{EstimatorFault, Supervisor, SupervisorConfig, TickFacts};
use usm_recording::snapshot::motion_code;

/// A validated command on its way to the loop. Plain `Copy` data, so it
/// crosses the lock-free hand-off without allocating.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LoopCommand {
    SetpointAbsolute {
        id: u64,
        counts: i64,
    },
    SetpointRelative {
        id: u64,
        delta_counts: i64,
    },
    Enable {
        id: u64,
    },
    Disable {
        id: u64,
    },
    /// Emit a controller snapshot after this tick (handled by the runner).
    Snapshot {
        id: u64,
    },
    /// Leave a latched fault for Disabled.
    Reset {
        id: u64,
    },
    /// A profiled move from the reference as it is (during a step, from
    /// the rotor) to `target_counts`.
    Move {
        id: u64,
        target_counts: i64,
        limits: MotionLimits,
    },
    /// Slow the reference (during a step, the rotor) to rest within `limits`.
    Stop {
        id: u64,
        limits: MotionLimits,
    },
    /// Follow `wave`, approached and let go of within `limits`.
    Track {
        id: u64,
        wave: Waveform,
        limits: MotionLimits,
    },
    /// Follow stream `stream_id` from its `first` point, approached within `limits`.
    TrackStream {
        id: u64,
        stream_id: u64,
        first: StreamPoint,
        limits: MotionLimits,
    },
    /// New gains and on-target settings (`usmctl set`), validated off the
    /// loop; the runner emits a snapshot after the tick, which records them.
    Tune {
        id: u64,
        live: LiveSettings,
        on_target_window_counts: f64,
        on_target_settle_periods: u32,
    },
    /// Find the reference mark as `plan` says (`usmctl home`).
    Home {
        id: u64,
        plan: HomingPlan,
    },
}

impl LoopCommand {
    pub fn id(&self) -> u64 {
        match *self {
            LoopCommand::SetpointAbsolute { id, .. }
            | LoopCommand::SetpointRelative { id, .. }
            | LoopCommand::Enable { id }
            | LoopCommand::Disable { id }
            | LoopCommand::Snapshot { id }
            | LoopCommand::Reset { id }
            | LoopCommand::Move { id, .. }
            | LoopCommand::Stop { id, .. }
            | LoopCommand::Track { id, .. }
            | LoopCommand::TrackStream { id, .. }
            | LoopCommand::Tune { id, .. }
            | LoopCommand::Home { id, .. } => id,
        }
    }
}

/// What the runner knows about this tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TickTiming {
    /// Index of the control period (skipped periods count).
    pub tick: u64,
    /// Deadline of this tick, CLOCK_MONOTONIC (or virtual) nanoseconds.
    pub timestamp_ns: u64,
    /// Periods since the previous tick: 1, more after missed deadlines, 0 at the first tick.
    pub elapsed_periods: u32,
    pub wakeup_latency_ns: u32,
    pub overruns: u64,
}

pub struct LoopBody<B: Backend, C: PositionController = SelfTuningController> {
    backend: B,
    controller: C,
    period_ns: u32,
    mode: Mode,
    fault: FaultCode,
    setpoint_counts: i64,
    position_counts: i64,
    /// The setpoint becomes the measured position at the first tick.
    setpoint_known: bool,
    last_command_id: u64,
    last_u0: f64,
    last_innovation: f64,
    last_timing: TickTiming,
    supervisor: Supervisor,
    /// |phase| at which the drive is saturated, degrees.
    phase_limit_deg: f64,
    /// The phase written on the previous tick.
    last_phase_deg: f64,
    /// The estimator failed: the fixed-gain law drives until the next enable.
    fallback: bool,
    /// What the controller tracks: the setpoint, or a move's profile.
    reference: Reference,
    /// The controller's delay d: the law is fed the reference d ticks ahead.
    feedforward_periods: u32,
    /// w(k+d) as this tick computed it, for the state sample.
    ahead_counts: f64,
    on_target: OnTarget,
    on_target_now: bool,
    /// A streamed trajectory's points, from the command thread.
    points: PointQueue,
    /// Homing, the offset it set, and the switches. Everything else here
    /// is in the encoder's counts; the offset applies where positions come
    /// in (commands) and go out (the state sample).
    referencing: Referencing,
    /// The rotor's last readings: its speed, for a move that starts while
    /// a step is under way.
    measured: MeasuredMotion,
}

/// A held reference this far from the rotor, counts, is a step still
/// under way: a move, a stop or a wave starts from the rotor instead
/// (a rotor at rest on its target lies within a count or two of it).
const STEP_UNDER_WAY_COUNTS: f64 = 2.0;

/// How a loop body runs, besides its backend and controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopSettings {
    pub period_ns: u32,
    pub start_enabled: bool,
    pub supervisor: SupervisorConfig,
    /// The controller's |phase| limit, at which the drive counts as
    /// saturated, degrees.
    pub phase_limit_deg: f64,
    pub on_target_window_counts: f64,
    pub on_target_settle_periods: u32,
    /// Periods a switch level must hold to count.
    pub debounce_periods: u32,
}

impl LoopSettings {
    /// The settings a configuration gives (the period is validated to at
    /// most 100 ms, far inside u32 nanoseconds).
    pub fn from_config(config: &Config, start_enabled: bool) -> LoopSettings {
        LoopSettings {
            period_ns: config.loop_.period_ns as u32,
            start_enabled,
            supervisor: config.supervisor,
            phase_limit_deg: config.controller.phase_limit_deg,
            on_target_window_counts: config.motion.on_target_window_counts,
            on_target_settle_periods: config.motion.settle_periods(config.loop_.period_ns),
            debounce_periods: config.homing.debounce_periods(config.loop_.period_ns),
        }
    }

    /// Default supervision at the given period.
    pub fn new(period_ns: u32, start_enabled: bool) -> LoopSettings {
        let motion = crate::motion_config::MotionConfig::default();
        LoopSettings {
            period_ns,
            start_enabled,
            supervisor: SupervisorConfig::default(),
            phase_limit_deg: usm_control::ControllerConfig::default().phase_limit_deg,
            on_target_window_counts: motion.on_target_window_counts,
            on_target_settle_periods: motion.settle_periods(u64::from(period_ns)),
            debounce_periods: crate::homing::HomingConfig::default()
                .debounce_periods(u64::from(period_ns)),
        }
    }
}

impl<B: Backend> LoopBody<B> {
    /// The loop the daemon runs on any backend: the self-tuning controller
    /// and the supervisor as configured.
    pub fn from_config(
        backend: B,
        config: &Config,
        start_enabled: bool,
    ) -> Result<LoopBody<B>, ControllerConfigError> {
        let controller = SelfTuningController::new(config.controller)?;
        Ok(LoopBody::new(
            backend,
            controller,
            LoopSettings::from_config(config, start_enabled),
        ))
    }
}

impl<B: Backend, C: PositionController> LoopBody<B, C> {
    pub fn new(backend: B, controller: C, settings: LoopSettings) -> Self {
        let feedforward_periods = controller
            .telemetry()
            .orders
            .map_or(1, |orders| orders.d() as u32);
        LoopBody {
            backend,
            controller,
            period_ns: settings.period_ns,
            mode: if settings.start_enabled {
                Mode::Enabled
            } else {
                Mode::Disabled
            },
            fault: FaultCode::None,
            setpoint_counts: 0,
            position_counts: 0,
            setpoint_known: false,
            last_command_id: 0,
            last_u0: 0.0,
            last_innovation: 0.0,
            last_timing: TickTiming::default(),
            supervisor: Supervisor::new(settings.supervisor, settings.period_ns),
            phase_limit_deg: settings.phase_limit_deg,
            last_phase_deg: 0.0,
            fallback: false,
            reference: Reference::new(f64::from(settings.period_ns) * 1e-9),
            feedforward_periods,
            ahead_counts: 0.0,
            on_target: OnTarget::new(
                settings.on_target_window_counts,
                settings.on_target_settle_periods,
            ),
            on_target_now: false,
            points: PointQueue::default(),
            referencing: Referencing::new(settings.debounce_periods),
            measured: MeasuredMotion::default(),
        }
    }

    /// Where a streamed trajectory's points come from (the daemon's
    /// command thread); without it a stream runs dry at once.
    pub fn attach_points(&mut self, points: PointQueue) {
        self.points = points;
    }

    /// True while the fixed-gain fallback drives (after an estimator failure).
    pub fn in_fallback(&self) -> bool {
        self.fallback
    }

    /// The latched fault, `None` unless in Fault.
    pub fn fault(&self) -> FaultCode {
        self.fault
    }

    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Streamed trajectories that ran dry so far.
    pub fn stream_dry_count(&self) -> u32 {
        self.reference.dry_count()
    }

    /// The position the last tick read, the encoder's counts (the state
    /// sample adds the homing offset).
    pub fn position_counts(&self) -> i64 {
        self.position_counts
    }

    /// Homing, its offset and the switches.
    pub fn referencing(&self) -> &Referencing {
        &self.referencing
    }

    pub fn backend(&self) -> &B {
        &self.backend
    }

    /// For tests and tools that rig the backend between ticks.
    pub fn backend_mut(&mut self) -> &mut B {
        &mut self.backend
    }

    pub fn controller(&self) -> &C {
        &self.controller
    }

    /// Applies a command between ticks. Setpoints while the drive is not
    /// enabled are dropped (the command server refuses them already; this
    /// covers one that crossed a disable in flight), and so are targets
    /// while homing or towards a limit being escaped.
    pub fn apply(&mut self, command: LoopCommand) {
        let enabled = self.mode == Mode::Enabled;
        // Homing owns the reference: only stop, disable and tuning reach it.
        let free = enabled && !self.referencing.homing();
        match command {
            LoopCommand::SetpointAbsolute { counts, .. } if free => {
                if let Some(target) = self.allowed_target(counts) {
                    self.step_to(target);
                }
            }
            LoopCommand::SetpointRelative { delta_counts, .. } if free => {
                let from = self.referencing.to_operator(self.setpoint_counts);
                if let Some(target) = self.allowed_target(from.saturating_add(delta_counts)) {
                    self.step_to(target);
                }
            }
            LoopCommand::Move {
                target_counts,
                limits,
                ..
            } if free => {
                if let Some(target) = self.allowed_target(target_counts) {
                    self.setpoint_counts = target;
                    self.start_from_rotor();
                    self.reference.move_to(target as f64, &limits);
                    self.on_target.clear();
                }
            }
            LoopCommand::Stop { limits, .. } if enabled => {
                self.referencing.abort(HomingFailure::Stopped);
                self.start_from_rotor();
                self.reference.stop(&limits);
                self.take_rest_as_setpoint();
            }
            // Waves and streams go both ways: not while escaping a limit.
            LoopCommand::Track { wave, limits, .. } if free && !self.referencing.escaping() => {
                // The command server keeps the whole wave inside the soft limits.
                self.setpoint_counts = self.encoder_target(wave.center_counts.round() as i64);
                let offset = self.referencing.offset_counts() as f64;
                let wave = Waveform {
                    center_counts: wave.center_counts - offset,
                    ..wave
                };
                self.start_from_rotor();
                self.reference.track(wave, &limits);
                self.on_target.clear();
            }
            LoopCommand::TrackStream {
                stream_id,
                first,
                limits,
                ..
            } if free && !self.referencing.escaping() => {
                let offset = self.referencing.offset_counts();
                self.points.follow(stream_id, offset);
                self.setpoint_counts = self.encoder_target(first.position_counts.round() as i64);
                let first = StreamPoint {
                    position_counts: first.position_counts - offset as f64,
                    ..first
                };
                self.start_from_rotor();
                self.reference.track_stream(first, &limits);
                self.on_target.clear();
            }
            LoopCommand::Tune {
                live,
                on_target_window_counts,
                on_target_settle_periods,
                ..
            } => {
                self.controller.retune(&live);
                self.phase_limit_deg = live.phase_limit_deg;
                self.on_target = OnTarget::new(on_target_window_counts, on_target_settle_periods);
            }
            // `here` needs no motion, so it is taken with the drive off too.
            LoopCommand::Home { plan, .. }
                if free || (self.mode == Mode::Disabled && plan.method == HomingMethod::Here) =>
            {
                // Every method but `here` starts with a search move, at once.
                if free && plan.method != HomingMethod::Here {
                    self.start_from_rotor();
                }
                let idle = self.reference.motion() == Motion::Idle;
                let order = self.referencing.begin(plan, self.position_counts, idle);
                self.follow(order);
            }
            LoopCommand::Enable { .. } if self.mode == Mode::Disabled => {
                self.mode = Mode::Enabled;
                // Hold where the rotor is; never jump to a stale target.
                self.step_to(self.position_counts);
                self.supervisor.rearm();
                self.fallback = false;
                self.referencing.arm_escape(FaultCode::None);
            }
            LoopCommand::Disable { .. } if self.mode == Mode::Enabled => {
                self.mode = Mode::Disabled;
                self.referencing.abort(HomingFailure::Disabled);
                self.freeze_reference();
            }
            LoopCommand::Reset { .. } if self.mode == Mode::Fault => {
                self.referencing.arm_escape(self.fault);
                self.mode = Mode::Disabled;
                self.fault = FaultCode::None;
                self.step_to(self.position_counts);
                self.supervisor.rearm();
            }
            _ => {}
        }
        self.last_command_id = self.last_command_id.max(command.id());
    }

    /// An operator's target, kept within the soft limits (which count from
    /// the reference), in the encoder's counts. The command server refuses
    /// targets outside the limits; this keeps one that raced a limit change
    /// (or a relative sum) inside.
    fn encoder_target(&self, operator_counts: i64) -> i64 {
        let config = self.supervisor.config();
        // max/min rather than clamp: never a panic, whatever the limits.
        let limited = operator_counts
            .max(config.min_position_counts)
            .min(config.max_position_counts);
        self.referencing.to_encoder(limited)
    }

    /// [`Self::encoder_target`], unless it lies towards a limit being escaped.
    fn allowed_target(&self, operator_counts: i64) -> Option<i64> {
        let target = self.encoder_target(operator_counts);
        let blocked = self.referencing.blocks(target as f64, self.position_counts);
        (!blocked).then_some(target)
    }

    /// Carries out what the homing sequence ordered.
    fn follow(&mut self, order: Order) {
        match order {
            Order::MoveTo {
                target_counts,
                limits,
            } => {
                self.setpoint_counts = target_counts.round() as i64;
                self.reference.move_to(target_counts, &limits);
                self.on_target.clear();
            }
            Order::Stop { limits } => {
                self.reference.stop(&limits);
                self.setpoint_counts = self.reference.target_counts().round() as i64;
            }
            // Found or failed, the reference is at rest (or is stopped by
            // the fault that failed it).
            Order::Wait | Order::Referenced { .. } | Order::Failed(_) => {}
        }
    }

    /// The setpoint becomes where the reference will come to rest (a stop,
    /// or a wave's end), kept within the soft limits.
    fn take_rest_as_setpoint(&mut self) {
        let rest = self.reference.target_counts().round() as i64;
        self.setpoint_counts = self.encoder_target(self.referencing.to_operator(rest));
    }

    /// With the drive off the reference stops where it is: no move goes on
    /// without the motor.
    fn freeze_reference(&mut self) {
        let now = self.reference.now().position_counts;
        self.reference.hold(now);
        self.refresh_ahead();
    }

    /// w(k+d) of the reference as it is now, kept for the state sample so
    /// that a tick samples the plan ahead once.
    fn refresh_ahead(&mut self) -> f64 {
        self.ahead_counts = self.reference.ahead_counts(self.feedforward_periods);
        self.ahead_counts
    }

    /// A held reference the rotor has not reached (a step under way, or
    /// one it stalled behind) is not where a move, a stop or a wave should
    /// start from: the reference takes the rotor's position and speed.
    /// Only right before one of those plans from it (a held reference
    /// with a speed is no state to stay in).
    fn start_from_rotor(&mut self) {
        let held = self.reference.now().position_counts;
        let rotor = self.position_counts as f64;
        if self.reference.motion() == Motion::Idle && (held - rotor).abs() > STEP_UNDER_WAY_COUNTS {
            let period_s = f64::from(self.period_ns) * 1e-9;
            self.reference.start_from(self.measured.kinematic(period_s));
        }
    }

    /// The paper's step: the reference takes the target at once.
    fn step_to(&mut self, counts: i64) {
        self.setpoint_counts = counts;
        self.reference.hold(counts as f64);
        self.on_target.clear();
    }

    /// read → update → write, then describe the tick in `out`. `out.seq`
    /// and `out.exec_time_ns` are the runner's to fill.
    pub fn tick(&mut self, timing: &TickTiming, out: &mut StateSample) {
        self.last_timing = *timing;
        let drive = match self.backend.read(timing.elapsed_periods) {
            Ok(reading) => {
                let moved = reading.position_counts != self.position_counts;
                self.position_counts = reading.position_counts;
                self.measured.push(reading.position_counts, timing.tick);
                self.referencing.sense(
                    &reading.inputs,
                    reading.position_counts,
                    timing.elapsed_periods,
                );
                if !self.setpoint_known {
                    self.step_to(reading.position_counts);
                    self.setpoint_known = true;
                }
                match self.supervise(timing, moved) {
                    Some(fault) => self.trip(fault),
                    None => self.update(),
                }
            }
            Err(error) => self.trip(error.fault_code()),
        };
        let drive = match self.backend.write(drive) {
            Ok(()) => drive,
            Err(error) => {
                let off = self.trip(error.fault_code());
                // Best effort: the backend has already failed once.
                let _ = self.backend.write(off);
                off
            }
        };
        self.last_phase_deg = if drive.enabled { drive.phase_deg } else { 0.0 };
        let error_counts = self.reference.target_counts() - self.position_counts as f64;
        self.on_target_now = self.on_target.update(
            self.mode == Mode::Enabled && self.reference.motion() == Motion::Idle,
            error_counts,
            timing.elapsed_periods,
        );
        self.describe(timing, drive, out);
    }

    /// The supervisor's verdict on this tick: jumps always, the rest while enabled.
    fn supervise(&mut self, timing: &TickTiming, moved: bool) -> Option<FaultCode> {
        let elapsed = timing.elapsed_periods;
        if let Some(trip) = self.supervisor.observe(self.position_counts, elapsed) {
            return Some(trip.fault);
        }
        if self.mode != Mode::Enabled {
            return None;
        }
        if let Some(fault) = self.referencing.limit_trip() {
            return Some(fault);
        }
        let facts = TickFacts {
            position_counts: self.referencing.to_operator(self.position_counts),
            setpoint_counts: self.referencing.to_operator(self.setpoint_counts),
            last_phase_deg: self.last_phase_deg,
            phase_limit_deg: self.phase_limit_deg,
            elapsed_periods: elapsed,
            // Until the mark is found the soft limits mean nothing.
            soft_limits: !self.referencing.homing(),
        };
        self.supervisor
            .check_enabled(&facts, moved)
            .map(|trip| trip.fault)
    }

    /// Drive off, phase 0: the last thing the loop does. `out` describes
    /// the stopped axis (same tick as the last one).
    pub fn shutdown(&mut self, out: &mut StateSample) {
        if self.mode == Mode::Enabled {
            self.mode = Mode::Disabled;
        }
        self.last_u0 = 0.0;
        // Best effort: there is nothing left to do if the backend refuses now.
        let _ = self.backend.write(DriveCommand::OFF);
        self.refresh_ahead();
        let timing = self.last_timing;
        self.describe(&timing, DriveCommand::OFF, out);
    }

    /// The reference one tick on; a wave that ends hands its rest to the setpoint.
    fn advance_reference(&mut self) {
        let was_tracking = self.reference.motion() == Motion::Tracking;
        self.reference
            .advance(self.last_timing.elapsed_periods, &mut self.points);
        if was_tracking && self.reference.motion() != Motion::Tracking {
            self.take_rest_as_setpoint();
        }
    }

    fn update(&mut self) -> DriveCommand {
        let position = self.position_counts as f64;
        match self.mode {
            Mode::Enabled if self.fallback => {
                self.referencing.abort(HomingFailure::Fault);
                self.controller.observe(position);
                self.advance_reference();
                self.refresh_ahead();
                self.fixed_gain()
            }
            Mode::Enabled => {
                if self.referencing.homing() {
                    let idle = self.reference.motion() == Motion::Idle;
                    let order = self.referencing.step(self.position_counts, idle);
                    self.follow(order);
                }
                self.advance_reference();
                let ahead = self.refresh_ahead();
                // A reference that moves (a profile, a wave) is fed forward
                // along its course; a held one is the paper's setpoint. A
                // recording says which (`verify` tells the controller alike).
                let along = Along::of(self.reference.motion(), self.setpoint_counts as f64);
                let output = self.controller.step_along(position, ahead, along);
                if self.controller.health() != Health::Healthy {
                    return match self.supervisor.config().estimator_fault {
                        EstimatorFault::Trip => self.trip(FaultCode::Estimator),
                        EstimatorFault::FixedGain => {
                            self.fallback = true;
                            self.fixed_gain()
                        }
                    };
                }
                self.last_u0 = output.u0;
                self.last_innovation = output.innovation;
                DriveCommand {
                    enabled: true,
                    phase_deg: output.phase_deg,
                }
            }
            Mode::Disabled | Mode::Fault => {
                self.controller.observe(position);
                // Held still: w(k+d) is where it rests, no plan is sampled.
                self.refresh_ahead();
                self.last_u0 = 0.0;
                self.last_innovation = 0.0;
                DriveCommand::OFF
            }
        }
    }

    /// The fallback: phase proportional to the error, within the limit.
    fn fixed_gain(&mut self) -> DriveCommand {
        let error = self.reference.now().position_counts - self.position_counts as f64;
        self.last_u0 = error;
        self.last_innovation = 0.0;
        DriveCommand {
            enabled: true,
            phase_deg: FixedGainLaw {
                gain_deg_per_count: self.supervisor.config().fallback_kp_deg_per_count,
                phase_limit_deg: self.phase_limit_deg,
            }
            .phase_deg(error),
        }
    }

    /// Latches the first fault: later ones while in Fault do not replace it.
    fn trip(&mut self, fault: FaultCode) -> DriveCommand {
        if self.mode != Mode::Fault {
            self.mode = Mode::Fault;
            self.fault = fault;
            self.referencing.abort_on_fault(fault);
            self.freeze_reference();
        }
        DriveCommand::OFF
    }

    fn describe(&self, timing: &TickTiming, drive: DriveCommand, out: &mut StateSample) {
        let telemetry = self.controller.telemetry();
        let reference = self.reference.now();
        let referencing = &self.referencing;
        let offset = referencing.offset_counts();
        let (model_n, model_m, model_d) = telemetry.orders.map_or((0, 0, 0), |orders| {
            (orders.n() as u32, orders.m() as u32, orders.d() as u32)
        });
        *out = StateSample {
            seq: out.seq,
            tick: timing.tick,
            timestamp_ns: timing.timestamp_ns,
            setpoint_counts: referencing.to_operator(self.setpoint_counts),
            position_counts: referencing.to_operator(self.position_counts),
            error_counts: self.setpoint_counts.saturating_sub(self.position_counts),
            reference_counts: reference.position_counts + offset as f64,
            reference_velocity_counts_per_s: reference.velocity_counts_per_s,
            reference_ahead_counts: self.ahead_counts,
            u0: self.last_u0,
            phase_deg: drive.phase_deg,
            theta: telemetry.theta,
            p_trace: telemetry.p_trace,
            innovation: self.last_innovation,
            overruns: timing.overruns,
            last_command_id: self.last_command_id,
            estimator_resets: telemetry.estimator_resets,
            dead_zone_estimate_deg: telemetry.dead_zone_estimate_deg,
            position_offset_counts: offset,
            samples_dropped: out.samples_dropped,
            wakeup_latency_ns: timing.wakeup_latency_ns,
            exec_time_ns: 0,
            period_ns: self.period_ns,
            counts_per_rev: self.backend.counts_per_rev(),
            schema_version: usm_shm_schema::SCHEMA_VERSION,
            mode: self.mode.code(),
            fault_code: self.fault.code(),
            theta_len: telemetry.theta_len as u32,
            model_n,
            model_m,
            model_d,
            law: law_code(telemetry.law, self.fallback).code(),
            motion: motion_code(self.reference.motion()).code(),
            on_target: u32::from(self.on_target_now),
            stream_dry_count: self.reference.dry_count(),
            referenced: u32::from(referencing.referenced()),
            homing: referencing.phase().code(),
            homing_failure: referencing.failure().code(),
            homing_attempts: referencing.attempts(),
            switches: referencing.switch_bits(),
        };
    }
}
