//! The self-tuning controller as one plain struct: each tick takes the
//! measured position and the setpoint, identifies, computes u0 and returns
//! the phase command u = φ* + Kp·u0 limited to ±90°.
//!
//! Which u0 the estimator's regressor and the law's input history hold is a
//! named choice ([`U0History`]): the u0 the applied (limited) phase stands
//! for, the default; or u0 as the law computed it before the ±90° limit,
//! which is the paper taken literally and what reproduces its Table 2.

use crate::brake::{keeps_coasting, last_tick_speed, should_coast};
use crate::config::{ControllerConfig, ControllerConfigError, LiveSettings, U0History};
use crate::course::{COURSE_LEN, Course};
use crate::dead_zone::DeadZoneLearner;
use crate::lag::LagEstimator;
use crate::law::{LawInputs, control_input};
use crate::orders::{MAX_N, ModelOrders};
use crate::position_controller::{
    ActiveLaw, Along, ControlOutput, Health, PositionController, Telemetry,
};
use crate::rls::{Rls, RlsConfig, THETA_CAPACITY, Vector};
use crate::short_move::{MotorFacts, ShortMove};
use crate::state::{ControllerState, HISTORY_LEN as HISTORY};
use crate::trend::ReferenceTrend;

/// The dead-zone the coast's first tick is driven through until the
/// learner has one that way: the calibrated motor's, degrees. Without it
/// that tick is often inside a first move's dead-zone, and the coast
/// rests counts short (1.5–3° did alike on the family).
const PRIOR_DEAD_ZONE_DEG: f64 = 2.2;

/// On a flickering reading the rotor is on target, and the drive off,
/// while the median of the course is within this of the target, counts:
/// most readings are the target's count, or as many the target's as a
/// neighbour's (a rotor near the edge of its count). The median, not the
/// mean: on a motor whose load makes a tick of drive more than a count,
/// one reading two off moved the mean out, and the drive it then gave
/// threw the rotor two counts past.
const NOISY_ON_TARGET_COUNTS: f64 = 0.5;

/// The end of a profiled move is the held target's, as a step's is, once
/// w(k+d) is within this of it, counts, and the dead-zone learner finds
/// the rotor stalled off the reference. A move creeps into its target,
/// and a rotor with a wide dead-zone stalls behind it; the learner's ramp
/// then ran it past where a load helped that way (motor 15 of the family:
/// a count; 20: 3 counts). Held, the brake and the short-move planner
/// finish it. A rotor that keeps up (the calibrated motor's, creeping
/// through the count before the target) is left to the law, which
/// arrives as the profile ends.
const MOVE_END_COUNTS: f64 = 0.5;

/// An estimated aᵢ past this has drifted off any motor's model (see
/// `restart_if_drifted`): 50 is eight times the most a model of order 4
/// with its poles in the unit disc has. The default's results on the
/// family do not change with it; a bound of 10 changed them (some moves'
/// estimates pass 10, and the law copes).
const A_BOUND: f64 = 50.0;

/// The motor counts as resting after this many ticks without an encoder
/// count (about 50 ms); only then may the estimator's covariance be reset.
const REST_TICKS: u32 = 50;

#[derive(Debug, Clone)]
pub struct SelfTuningController {
    config: ControllerConfig,
    /// The config's orders, checked once.
    orders: ModelOrders,
    rls: Rls,
    /// y(k−1), y(k−2), …
    y_past: [f64; HISTORY],
    /// u0(k−1), u0(k−2), … as [`U0History`] says.
    u0_past: [f64; HISTORY],
    primed: bool,
    resets: u64,
    /// The last step re-initialised the estimator.
    reinitialised: bool,
    dead_zone: DeadZoneLearner,
    /// Ticks since the encoder last changed.
    ticks_at_rest: u32,
    /// The course of the reference fed to the law, for its feed-forward.
    trend: ReferenceTrend,
    /// The motor's speed lag, for braking on a held reference.
    lag: LagEstimator,
    /// Short moves from rest on a held reference, planned in bursts.
    short_move: ShortMove,
}

impl SelfTuningController {
    pub fn new(config: ControllerConfig) -> Result<SelfTuningController, ControllerConfigError> {
        config.validate()?;
        let orders = config.orders()?;
        let rls_config = RlsConfig {
            forgetting: config.forgetting,
            p0: config.p0,
            p_trace_max: config.p_trace_max,
        };
        let rls = Rls::new(rls_config, config.theta_initial(), orders.theta_len());
        Ok(SelfTuningController {
            config,
            orders,
            rls,
            y_past: [0.0; HISTORY],
            u0_past: [0.0; HISTORY],
            primed: false,
            resets: 0,
            reinitialised: false,
            dead_zone: DeadZoneLearner::default(),
            ticks_at_rest: 0,
            trend: ReferenceTrend::default(),
            lag: LagEstimator::default(),
            short_move: ShortMove::default(),
        })
    }

    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// One closed-loop tick: identify with y(k), then u0(k) and u(k).
    pub fn next_control_output(
        &mut self,
        position_counts: f64,
        setpoint_counts: f64,
    ) -> ControlOutput {
        self.next_control_output_along(position_counts, setpoint_counts, Along::Held)
    }

    /// [`Self::next_control_output`] with w(k+d) = `setpoint_counts` on a
    /// reference that moves `along` a course or is held: the law feeds a
    /// moving reference's course forward; a held one (the paper's step)
    /// gets no feed-forward at all.
    pub fn next_control_output_along(
        &mut self,
        position_counts: f64,
        setpoint_counts: f64,
        along: Along,
    ) -> ControlOutput {
        let (setpoint_counts, moving) = self.steer(position_counts, setpoint_counts, along);
        // The reference fed last tick (a held one, the target then).
        let reference_before = self.trend.ahead_counts()[0];
        if moving {
            self.trend.push(setpoint_counts);
        } else {
            self.trend.rest_at(setpoint_counts);
        }
        self.prime(position_counts);
        if position_counts == self.y_past[0] {
            self.ticks_at_rest = self.ticks_at_rest.saturating_add(1);
        } else {
            self.ticks_at_rest = 0;
        }
        // A short move's bursts are the drive's; the histories see the
        // drive off, as between enables, so the law takes over cleanly.
        let settling = self.config.braking && self.config.dead_zone_learning && !moving;
        let facts = MotorFacts {
            lag_ticks: self.lag.lag_ticks(),
            full_speed: self.lag.full_speed_counts_per_tick(),
            phase_limit_deg: self.config.phase_limit_deg,
            ticks_at_rest: self.ticks_at_rest,
        };
        if let Some(phase_deg) =
            self.short_move
                .next_phase_deg(position_counts, setpoint_counts, settling, &facts)
        {
            self.follow_undriven(position_counts);
            return ControlOutput {
                u0: 0.0,
                phase_deg,
                innovation: 0.0,
            };
        }
        let orders = self.orders;
        let (n, m, d) = (orders.n(), orders.m(), orders.d());
        let mut phi = Vector::zeros();
        phi.rows_mut(0, n).copy_from_slice(&self.y_past[..n]);
        phi.rows_mut(n, m + 1)
            .copy_from_slice(&self.u0_past[d - 1..d + m]);
        let at_rest = self.ticks_at_rest >= REST_TICKS;
        let update = self.rls.update(&phi, position_counts, at_rest);
        self.reinitialised = update.reset;
        if update.reset || self.restart_if_drifted() {
            self.resets += 1;
        }
        let innovation = update.innovation;
        if self.rls.theta()[n] < self.config.b0_min {
            self.rls.set_theta(n, self.config.b0_min);
        }

        let theta = self.rls.theta();
        let mut a = [0.0; MAX_N];
        for (a_i, minus_a_i) in a.iter_mut().zip(theta.iter()).take(n) {
            *a_i = -minus_a_i;
        }
        let mut y_recent = [0.0; MAX_N];
        y_recent[0] = position_counts;
        y_recent[1..n].copy_from_slice(&self.y_past[..n - 1]);
        let b = &theta.as_slice()[n..n + m + 1];
        let feedforward_u0 = self.feedforward_u0(&a[..n], b);
        let inputs = LawInputs {
            a: &a[..n],
            b,
            delay: d,
            lambda: self.config.lambda,
            setpoint: setpoint_counts,
            y_recent: &y_recent[..n],
            u0_past: &self.u0_past[..m + d - 1],
            feedforward_u0,
        };
        let u0 = control_input(self.config.law, &inputs);
        // A non-finite u0 (only from a non-finite setpoint, which callers
        // refuse) must not poison the history.
        let u0 = if u0.is_finite() { u0 } else { 0.0 };
        // y(k), y(k−1), …: the course braking and the lag estimate read.
        let mut course = [position_counts; COURSE_LEN];
        course[1..].copy_from_slice(&self.y_past);
        let braking = self.config.braking;
        let learning = self.config.dead_zone_learning;
        let readings = Course::new(&course);
        let error = setpoint_counts - position_counts;
        let law_phase_deg = self.phase(u0);
        let coasting = braking
            && !moving
            && self.coasts(&readings, setpoint_counts, reference_before, law_phase_deg);
        // The coast's first tick out of a cruise drives the gap it leaves.
        let coast_deg = if coasting {
            self.last_tick_deg(&course, setpoint_counts)
        } else {
            0.0
        };
        // On a held target, clean reading and all, the last count is the
        // short-move planner's once the rotor rests (the drive is off
        // until then), and on the target the drive is off: the law's answer
        // to the rotor's arrival, a reverse phase of a few degrees, would
        // push it back out where a load helps that way. A noisy reading is
        // never at rest for long: there the rotor is driven on, as the
        // dead-zone learner judges the mean, until the readings' median
        // says it is in the target's count.
        let held = settling && !readings.flickers;
        let on_target = settling
            && if readings.flickers {
                (setpoint_counts - readings.median_counts()).abs() <= NOISY_ON_TARGET_COUNTS
            } else {
                error == 0.0
            };
        let last_count = held && error != 0.0 && error.abs() <= 1.0;
        let drive_off = coasting || on_target || last_count;
        let phase_deg = if drive_off { coast_deg } else { law_phase_deg };
        let remembered = match self.config.u0_history {
            U0History::Applied => (phase_deg - self.config.phase_bias_deg) / self.config.kp,
            U0History::Commanded => u0,
        };
        self.push_history(position_counts, remembered);
        // The inverse dead-zone linearises the motor, so the estimator keeps
        // seeing the law's own (uncompensated) input.
        let phase_deg = if learning {
            let limit = self.config.phase_limit_deg;
            // The law's phase the tick before, from its remembered u0.
            let previous_phase_deg = self.phase(self.u0_past[1]);
            // The learner follows the motion while the drive is off too.
            let compensated = self.dead_zone.compensate_with(
                &readings,
                error,
                (phase_deg, previous_phase_deg),
                limit,
                !last_count,
            );
            if drive_off {
                coast_deg
            } else {
                compensated.clamp(-limit, limit)
            }
        } else {
            phase_deg
        };
        if braking {
            self.lag
                .observe(&course, phase_deg, self.config.phase_limit_deg);
        }
        ControlOutput {
            u0,
            phase_deg,
            innovation,
        }
    }

    /// New gains and law from the next tick on (validated by the caller
    /// as a config file's are); the model and its estimate carry on.
    pub fn retune(&mut self, live: &LiveSettings) {
        self.config = self.config.with_live(live);
        self.rls.set_forgetting(live.forgetting);
    }

    /// The u0 that keeps the identified model on the reference's course:
    /// [A(q⁻¹) − A(1)]·w(k+d) / B(1), which reads only differences of the
    /// reference, so it is 0 at rest whatever the position, and on a ramp
    /// of an integrating motor it is the input the ramp's speed takes.
    /// 0 when B(1) is too small to divide by.
    fn feedforward_u0(&self, a: &[f64], b: &[f64]) -> f64 {
        let trend = &self.trend;
        if !self.config.feedforward || trend.is_flat() {
            return 0.0;
        }
        let gain: f64 = b.iter().sum();
        if gain < self.config.b0_min {
            return 0.0;
        }
        let course: f64 = a
            .iter()
            .enumerate()
            .map(|(i, a_i)| a_i * trend.behind_counts(i + 1))
            .sum();
        // A poorly identified B(1) must not ask for more than the drive
        // can give: no more than the u0 at which the phase saturates.
        let saturating_u0 = self.config.phase_limit_deg / self.config.kp;
        (course / gain).clamp(-saturating_u0, saturating_u0)
    }

    /// A tick with the drive off: the histories follow the motor (u0 = 0),
    /// the estimator learns nothing, so enabling later starts from the truth.
    pub fn observe_without_drive(&mut self, position_counts: f64) {
        self.prime(position_counts);
        self.follow_undriven(position_counts);
        // A short move the drive went off in is judged afresh after.
        self.short_move.interrupt();
    }

    /// The histories and learners follow a tick the law did not drive.
    fn follow_undriven(&mut self, position_counts: f64) {
        self.push_history(position_counts, 0.0);
        self.dead_zone.observe_without_drive(position_counts);
        self.lag.interrupt();
    }

    /// Learned dead-zone compensation, degrees.
    pub fn dead_zone_estimate_deg(&self) -> f64 {
        self.dead_zone.estimate_deg()
    }

    /// Identified θ = [-a1 … -an, b0 … bm].
    pub fn theta(&self) -> &[f64] {
        &self.rls.theta().as_slice()[..self.rls.len()]
    }

    pub fn p_trace(&self) -> f64 {
        self.rls.p_trace()
    }

    /// Times the estimator started again from θ0: it went non-finite (a
    /// fault the loop acts on), or its estimate drifted off any motor's
    /// model (`restart_if_drifted`, none).
    pub fn estimator_resets(&self) -> u64 {
        self.resets
    }

    /// Times P was reset to P0 against wind-up (trace past `p_trace_max`).
    pub fn covariance_resets(&self) -> u64 {
        self.rls.covariance_resets()
    }

    /// The whole state, to continue from later.
    pub fn state(&self) -> ControllerState {
        let (theta, covariance) = self.rls.state();
        let mut theta_out = [0.0; THETA_CAPACITY];
        theta_out.copy_from_slice(theta.as_slice());
        ControllerState {
            theta: theta_out,
            covariance,
            y_past: self.y_past,
            u0_past: self.u0_past,
            estimator_resets: self.resets,
            covariance_resets: self.rls.covariance_resets(),
            ticks_at_rest: self.ticks_at_rest,
            primed: self.primed,
            dead_zone: self.dead_zone.save(),
            lag: self.lag.save(),
            short_move: self.short_move.save(),
            reference_past: self.trend.ahead_counts(),
            live: self.config.live(),
        }
    }

    /// Continues from the state of a controller with the same configuration.
    pub fn restore(&mut self, state: &ControllerState) {
        self.rls.restore(
            &Vector::from_row_slice(&state.theta),
            &state.covariance,
            state.covariance_resets,
        );
        self.resets = state.estimator_resets;
        self.reinitialised = false;
        self.ticks_at_rest = state.ticks_at_rest;
        self.primed = state.primed;
        self.y_past = state.y_past;
        self.u0_past = state.u0_past;
        self.dead_zone.load(&state.dead_zone);
        self.lag.load(&state.lag);
        self.short_move.load(&state.short_move);
        self.trend = ReferenceTrend::from_ahead_counts(state.reference_past);
        self.retune(&state.live);
    }

    /// What the law steers to, and whether it moves: w(k+d) as given, or
    /// at the end of a profiled move the move's target, held (see
    /// [`MOVE_END_COUNTS`]) from then on: the short-move planner's bursts
    /// set the rotor moving, which is no reason to let go. Held last tick
    /// is read off the reference's course (a held one is the target all
    /// along), not kept. A rotor on the end is the law's (a wave's
    /// approach from its centre is such a move).
    fn steer(&self, position_counts: f64, ahead_counts: f64, along: Along) -> (f64, bool) {
        match along {
            Along::Move { end_counts }
                if (end_counts - ahead_counts).abs() <= MOVE_END_COUNTS
                    && position_counts != end_counts
                    && (self.dead_zone.stalled()
                        || self.trend.ahead_counts().iter().all(|&w| w == end_counts)) =>
            {
                (end_counts, false)
            }
            _ => (ahead_counts, along.moving()),
        }
    }

    /// Whether the drive is off this tick for a coast, on a held reference
    /// at `setpoint_counts` (`reference_before` the one fed last tick):
    /// the brake's, with this tick's drive at the speed the law's phase
    /// would take the rotor to where it drives towards the target; or one
    /// held on after it.
    fn coasts(
        &self,
        readings: &Course,
        setpoint_counts: f64,
        reference_before: f64,
        law_phase_deg: f64,
    ) -> bool {
        let course = readings.readings;
        let driven_speed = if law_phase_deg * (setpoint_counts - course[0]) > 0.0 {
            self.lag.driven_speed_counts_per_tick(law_phase_deg)
        } else {
            0.0
        };
        if should_coast(self.lag.lag_ticks(), course, setpoint_counts, driven_speed) {
            return true;
        }
        // The law's phase applied last tick, from its remembered u0: zero
        // when the drive was off (also after a disable, which remembers
        // u0 = 0, with φ* = 0). With `u0_history = commanded` the applied
        // phase is not remembered, and a coast is not held on.
        let drive_was_off = self.phase(self.u0_past[0]).abs() < 1e-9;
        // Held on only for the target it was braked for: a new setpoint
        // is the law's at once.
        let same_target = reference_before == setpoint_counts;
        drive_was_off && same_target && keeps_coasting(readings, setpoint_counts)
    }

    /// The phase of a coast's first tick, degrees: 0, or where the law
    /// drove at the phase limit towards the target last tick, the phase
    /// that takes the rotor towards [`last_tick_speed`] (v_top·sin φ),
    /// plus the dead-zone learned that way, or before one is, the
    /// calibrated motor's ([`PRIOR_DEAD_ZONE_DEG`]). Short of the speed is
    /// short of the target, which the short-move planner finishes.
    fn last_tick_deg(&self, course: &[f64], setpoint_counts: f64) -> f64 {
        let limit = self.config.phase_limit_deg;
        let direction = (setpoint_counts - course[0]).signum();
        let at_limit = self.phase(self.u0_past[0]) * direction >= limit;
        let Some(top_speed) = self
            .lag
            .settled_top_speed(direction, limit)
            .filter(|_| at_limit)
        else {
            return 0.0;
        };
        let speed = last_tick_speed(self.lag.lag_ticks(), course, setpoint_counts, top_speed);
        if speed <= 0.0 {
            return 0.0;
        }
        let learned_deg = self.dead_zone.estimate_towards_deg(direction);
        let dead_zone_deg = if learned_deg > 0.0 {
            learned_deg
        } else {
            PRIOR_DEAD_ZONE_DEG
        };
        let phase_deg = self.lag.phase_for_speed_deg(direction, speed) + direction * dead_zone_deg;
        phase_deg.clamp(-limit, limit)
    }

    /// Restarts the estimate from θ0 and P0 once an aᵢ has left the
    /// region any motor's model lies in, and says so. A model whose poles
    /// lie in the unit disc has |aᵢ| ≤ C(n, i) ≤ 6; past [`A_BOUND`] the
    /// estimate has drifted. A cruise at the phase limit does that: there
    /// y(k) = 2y(k−1) − y(k−2) holds whatever θ's other entries, so θ
    /// wanders along them (the encoder's rounding steers it) while P
    /// winds up in them. On the calibrated motor with an 8 ms lag, after
    /// 0 → 10 000, θ stood at [−1812, 1811, 195, 58] and the law drove the
    /// move 10 000 → 0 back the way it came. Not a fault: the estimate
    /// starts again as a cold move's does, and the restart is counted with
    /// the re-initialisations.
    fn restart_if_drifted(&mut self) -> bool {
        let n = self.orders.n();
        let drifted = self.rls.theta().iter().take(n).any(|a| a.abs() > A_BOUND);
        if drifted {
            self.rls.reset();
        }
        drifted
    }

    /// The first measurement fills the past as if the motor had been at rest.
    fn prime(&mut self, position_counts: f64) {
        if !self.primed {
            self.y_past = [position_counts; HISTORY];
            self.u0_past = [0.0; HISTORY];
            self.primed = true;
        }
    }

    fn push_history(&mut self, position_counts: f64, u0: f64) {
        self.y_past.copy_within(0..HISTORY - 1, 1);
        self.y_past[0] = position_counts;
        self.u0_past.copy_within(0..HISTORY - 1, 1);
        self.u0_past[0] = u0;
    }

    /// u = φ* + Kp·u0 within ±limit (eq. 6).
    fn phase(&self, u0: f64) -> f64 {
        let limit = self.config.phase_limit_deg;
        (self.config.phase_bias_deg + self.config.kp * u0).clamp(-limit, limit)
    }
}

impl PositionController for SelfTuningController {
    fn step(&mut self, position_counts: f64, setpoint_counts: f64) -> ControlOutput {
        self.next_control_output(position_counts, setpoint_counts)
    }

    fn step_along(
        &mut self,
        position_counts: f64,
        setpoint_counts: f64,
        along: Along,
    ) -> ControlOutput {
        self.next_control_output_along(position_counts, setpoint_counts, along)
    }

    fn retune(&mut self, live: &LiveSettings) {
        SelfTuningController::retune(self, live);
    }

    fn observe(&mut self, position_counts: f64) {
        self.observe_without_drive(position_counts);
    }

    fn health(&self) -> Health {
        let theta = self.theta();
        let p_trace = self.p_trace();
        if self.reinitialised {
            return Health::Reinitialised;
        }
        if !(theta.iter().all(|v| v.is_finite()) && p_trace.is_finite()) {
            return Health::NotFinite;
        }
        // The guard scales P to the bound: allow its rounding, no more.
        let b0 = theta[self.orders.n()];
        if p_trace > self.config.p_trace_max * (1.0 + 1e-9) || b0 < self.config.b0_min {
            return Health::PastBounds;
        }
        Health::Healthy
    }

    fn telemetry(&self) -> Telemetry {
        let theta = self.theta();
        let mut theta_out = [0.0; THETA_CAPACITY];
        theta_out[..theta.len()].copy_from_slice(theta);
        Telemetry {
            theta: theta_out,
            theta_len: theta.len(),
            p_trace: self.p_trace(),
            estimator_resets: self.resets,
            orders: Some(self.orders),
            law: ActiveLaw::SelfTuning(self.config.law),
            dead_zone_estimate_deg: self.dead_zone_estimate_deg(),
        }
    }

    fn state(&self) -> Option<ControllerState> {
        Some(SelfTuningController::state(self))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_configs_are_refused_with_the_accepted_range() {
        type Change = fn(&mut ControllerConfig);
        let cases: [(Change, &str); 5] = [
            (|c| c.kp = 0.0, "kp = 0"),
            (|c| c.lambda = f64::NAN, "lambda = NaN"),
            (|c| c.forgetting = 1.5, "(0, 1]"),
            (|c| c.phase_limit_deg = 120.0, "(0, 90]"),
            (|c| c.theta0_b0 = 0.0, "≥ b0_min"),
        ];
        for (change, words) in cases {
            let mut config = ControllerConfig::default();
            change(&mut config);
            let error = SelfTuningController::new(config)
                .expect_err(words)
                .to_string();
            assert!(error.contains(words), "{error}");
        }
    }

    #[test]
    fn phase_is_limited_but_u0_is_not() {
        let mut controller = SelfTuningController::new(ControllerConfig::default()).unwrap();
        let output = controller.next_control_output(0.0, 1000.0);
        assert_eq!(output.phase_deg, 90.0);
        // θ0 has b0 = 0.1: (0.1 + 1)·u0 = 1000 at rest on 0.
        assert!((output.u0 - 1000.0 / 1.1).abs() < 1e-9, "{}", output.u0);
        let output = controller.next_control_output(0.0, -1000.0);
        assert_eq!(output.phase_deg, -90.0);
    }

    /// The ticks of 40 on which a rotor held still at `position` is driven,
    /// after a first tick on the target: the target is then the law's, as
    /// at the end of a long move, not a short move's.
    fn driven_ticks(config: ControllerConfig, position: f64, along: Along) -> Vec<usize> {
        let mut controller = SelfTuningController::new(config).unwrap();
        controller.next_control_output_along(1000.0, 1000.0, along);
        (0..40)
            .filter(|_| {
                controller
                    .next_control_output_along(position, 1000.0, along)
                    .phase_deg
                    != 0.0
            })
            .collect()
    }

    #[test]
    fn the_last_count_of_a_held_target_is_planned_from_rest_and_the_target_left_undriven() {
        let default = ControllerConfig::default();
        // A count out and at rest, the law's for 3 ticks (the drive off),
        // then the short-move planner's: one-tick bursts, the first once
        // the reading has stood 10 ticks, the next once the 8-tick prior
        // lag has been waited out.
        assert_eq!(driven_ticks(default, 999.0, Along::Held), [9, 30]);
        assert_eq!(driven_ticks(default, 1001.0, Along::Held), [9, 30]);
        assert!(driven_ticks(default, 1000.0, Along::Held).is_empty());
        // Two counts out, on a moving reference, without braking or
        // without the learner: driven every tick, as the law alone.
        let every_tick: Vec<usize> = (0..40).collect();
        assert_eq!(driven_ticks(default, 998.0, Along::Held), every_tick);
        assert_eq!(driven_ticks(default, 999.0, Along::Course), every_tick);
        for config in [
            ControllerConfig {
                braking: false,
                ..default
            },
            ControllerConfig {
                dead_zone_learning: false,
                ..default
            },
        ] {
            assert_eq!(driven_ticks(config, 999.0, Along::Held), every_tick);
        }
    }

    #[test]
    fn a_move_whose_rotor_stalls_behind_its_end_is_finished_as_a_held_target() {
        // The rotor stands still on 999; the reference creeps into 1000.
        let driven = |ahead: f64, along: Along| -> Vec<usize> {
            let mut controller = SelfTuningController::new(ControllerConfig::default()).unwrap();
            controller.next_control_output_along(999.0, 999.0, Along::Held);
            (0..40)
                .filter(|_| {
                    controller
                        .next_control_output_along(999.0, ahead, along)
                        .phase_deg
                        != 0.0
                })
                .collect()
        };
        let end = Along::Move { end_counts: 1000.0 };
        let every_tick: Vec<usize> = (0..40).collect();
        // Within half a count of its end: the law's until the learner has
        // found the rotor stalled (10 ticks still, by the tick before),
        // then the last count of a held target: the drive off, and 20
        // ticks on the short-move planner's first burst.
        let held = driven(999.6, end);
        let law: Vec<usize> = (0..=10).collect();
        assert_eq!(held, [law, vec![31]].concat());
        // Farther from its end, or on a wave: the law's, every tick.
        assert_eq!(driven(999.4, end), every_tick);
        assert_eq!(driven(999.6, Along::Course), every_tick);
    }

    #[test]
    fn a_flickering_reading_is_on_target_by_its_median() {
        // Readings that flicker around `centre` (a count or two either
        // way), on a held target of 1000: the phases once the course has
        // turned back twice (its fourth reading).
        let flicker = [
            0.0, 1.0, -1.0, 0.0, 1.0, -2.0, 0.0, -1.0, 0.0, 1.0, 0.0, -1.0, 2.0,
        ];
        let phases_along = |centre: f64, offsets: &[f64]| {
            let mut controller = SelfTuningController::new(ControllerConfig::default()).unwrap();
            // A first tick on the target makes it the law's, not a short move's.
            controller.next_control_output_along(1000.0, 1000.0, Along::Held);
            let phases: Vec<f64> = offsets
                .iter()
                .map(|offset| {
                    controller
                        .next_control_output_along(centre + offset, 1000.0, Along::Held)
                        .phase_deg
                })
                .collect();
            phases[3..].to_vec()
        };
        let phases = |centre: f64| phases_along(centre, &flicker);
        // Most readings on the target: the drive is off, whatever the
        // reading of the tick (up to two counts off).
        let on_target = phases(1000.0);
        assert!(on_target.iter().all(|phase| *phase == 0.0), "{on_target:?}");
        // Also where readings over the target come often enough to move
        // the course's mean out of the half-count band (0.75 from the
        // eighth on), while half of them are on it: a band on the mean
        // drove the rotor out of its count here.
        let lopsided = [0.0, 2.0, 0.0, 1.0].repeat(3);
        let most_mean = lopsided
            .windows(COURSE_LEN)
            .map(|window| Course::new(window).mean_counts())
            .fold(0.0, f64::max);
        assert!(most_mean > NOISY_ON_TARGET_COUNTS, "{most_mean}");
        let on_target = phases_along(1000.0, &lopsided);
        assert!(on_target.iter().all(|phase| *phase == 0.0), "{on_target:?}");
        // Two counts short: driven towards the target (but for the ticks
        // the brake sees the reading come a count nearer: four of ten
        // from 1002, after the tick on 1000).
        for (centre, direction) in [(998.0, 1.0), (1002.0, -1.0)] {
            let phases = phases(centre);
            let driven = phases.iter().filter(|phase| **phase * direction > 0.0);
            assert!(driven.count() >= 6, "{centre} {phases:?}");
            assert!(
                phases.iter().all(|phase| *phase * direction >= 0.0),
                "{phases:?}"
            );
        }
    }

    #[test]
    fn once_braked_the_drive_stays_off_while_the_rotor_comes_on() {
        // A rotor that leaves rest 100 counts out at 9 counts a tick, and
        // is braked on the way (by its speed from rest, at 918), then
        // slows to a count a tick, well short of 1000: the phases at each
        // position, on a target of 1000 and from `new_target_at` on, 2000.
        let phases = |new_target_at: f64| {
            let mut controller = SelfTuningController::new(ControllerConfig::default()).unwrap();
            let course = (0..=5).map(|tick| 900.0 + 9.0 * f64::from(tick));
            let course = course
                .chain([950.0, 955.0])
                .chain((960..=975).map(f64::from));
            course
                .map(|position| {
                    let target = if position >= new_target_at {
                        2000.0
                    } else {
                        1000.0
                    };
                    let output =
                        controller.next_control_output_along(position, target, Along::Held);
                    (position, output.phase_deg)
                })
                .collect::<Vec<_>>()
        };
        let held = phases(f64::INFINITY);
        assert!(held[0].1 != 0.0, "{held:?}");
        // Until 962 the brake's own average over the course still sees the
        // coast reach the target; from 963 on it does not, but the drive
        // stays off while a count comes in two ticks, as the law would
        // drive it on with tens of degrees.
        for (position, phase_deg) in &held[2..] {
            assert_eq!(*phase_deg, 0.0, "at {position}: {held:?}");
        }
        // A new target further on is driven towards at once.
        let moved_on = phases(970.0);
        let at_970 = moved_on.iter().find(|(position, _)| *position == 970.0);
        assert!(
            at_970.is_some_and(|(_, phase_deg)| *phase_deg > 0.0),
            "{moved_on:?}"
        );
    }

    #[test]
    fn a_measured_top_speed_brakes_a_slow_rotor_before_the_law_drives_it_on() {
        // A rotor creeping a count a tick towards 1000: the phases of a
        // controller that knows nothing of the motor's top speed, and of
        // one that has measured 9 counts a tick at 90° each way.
        let phases = |full_speed: f64| {
            let mut controller = SelfTuningController::new(ControllerConfig::default()).unwrap();
            let mut state = controller.state();
            state.lag.full_speed_counts_per_tick = [full_speed; 2];
            controller.restore(&state);
            // From 41 counts out: the law's target, not a short move's.
            (959..=990)
                .map(|position| {
                    let output = controller.next_control_output_along(
                        f64::from(position),
                        1000.0,
                        Along::Held,
                    );
                    (position, output.phase_deg)
                })
                .collect::<Vec<_>>()
        };
        let braked = |phases: &[(i32, f64)]| {
            phases
                .iter()
                .find(|(_, phase_deg)| *phase_deg == 0.0)
                .map(|(position, _)| *position)
        };
        let (unknown, measured) = (phases(0.0), phases(9.0));
        // The prior lag's coast of 8 counts, the tick, and the count the
        // encoder cannot resolve: braked 10 counts out, driven until then.
        assert_eq!(braked(&unknown), Some(990));
        // The law's phase (80° there) drives towards 9·sin φ counts a
        // tick: braked once 8 + 8.9 + 1 reaches the counts to go, 17.
        assert_eq!(braked(&measured), Some(983), "{measured:?}");
    }

    /// A controller restored from a snapshot continues bit for bit.
    #[test]
    fn a_restored_controller_continues_exactly() {
        let config = ControllerConfig {
            dead_zone_learning: true,
            ..ControllerConfig::default()
        };
        let mut original = SelfTuningController::new(config).unwrap();
        let mut position = 20.0;
        let drive = |controller: &mut SelfTuningController, position: &mut f64| {
            let output = controller.next_control_output(*position, 1000.0);
            *position += (output.phase_deg / 20.0).round();
            output
        };
        for _ in 0..150 {
            drive(&mut original, &mut position);
        }
        let mut copy = SelfTuningController::new(config).unwrap();
        copy.restore(&original.state());
        let mut position_copy = position;
        for tick in 0..300 {
            let a = drive(&mut original, &mut position);
            let b = drive(&mut copy, &mut position_copy);
            assert_eq!(a, b, "tick {tick} after the restore");
        }
        assert_eq!(original.theta(), copy.theta());
        assert_eq!(original.state(), copy.state());
    }

    /// The second tick's prediction error shows which u0 was remembered:
    /// at rest on 0 the model predicts y = b0·u0(k−1) with θ0's b0 = 0.1.
    #[test]
    fn history_holds_the_applied_or_the_commanded_u0() {
        let second_innovation = |u0_history| {
            let config = ControllerConfig {
                u0_history,
                ..ControllerConfig::default()
            };
            let mut controller = SelfTuningController::new(config).unwrap();
            controller.next_control_output(0.0, 1000.0);
            controller.next_control_output(0.0, 1000.0).innovation
        };
        // First tick: u0 = 1000/1.1, the phase is limited to 90° = Kp·(90/Kp).
        let applied_u0 = 90.0 / ControllerConfig::default().kp;
        assert!((second_innovation(U0History::Applied) + 0.1 * applied_u0).abs() < 1e-9);
        assert!((second_innovation(U0History::Commanded) + 0.1 * 1000.0 / 1.1).abs() < 1e-9);
    }

    #[test]
    fn at_rest_on_target_the_phase_is_zero() {
        let mut controller = SelfTuningController::new(ControllerConfig::default()).unwrap();
        for _ in 0..10 {
            let output = controller.next_control_output(500.0, 500.0);
            assert!(output.phase_deg.abs() < 1e-9);
        }
    }

    #[test]
    fn theta_has_the_configured_length_and_a_positive_b0() {
        for (n, m) in [(1, 0), (2, 1), (4, 3)] {
            let config = ControllerConfig {
                n,
                m,
                ..ControllerConfig::default()
            };
            let mut controller = SelfTuningController::new(config).unwrap();
            // A motor that runs backwards would push b0 negative; projection keeps it positive.
            let mut y = 0.0;
            for _ in 0..200 {
                let output = controller.next_control_output(y, 1000.0);
                y -= output.u0 * 0.1;
            }
            assert_eq!(controller.theta().len(), n + m + 1);
            assert!(controller.theta()[n] >= config.b0_min);
        }
    }

    /// The controller judges its own estimate: a state past the guards
    /// (as if they had failed) is refused, each failure by name.
    #[test]
    fn health_names_each_failure() {
        let healthy = || {
            let mut controller = SelfTuningController::new(ControllerConfig::default()).unwrap();
            controller.next_control_output(0.0, 100.0);
            controller
        };
        assert_eq!(healthy().health(), Health::Healthy);
        let with_state = |change: fn(&mut ControllerState)| {
            let mut controller = healthy();
            let mut state = controller.state();
            change(&mut state);
            controller.restore(&state);
            controller.health()
        };
        // θ = [-a1, -a2, b0, b1] for the default n = 2, m = 1.
        assert_eq!(with_state(|s| s.theta[0] = f64::NAN), Health::NotFinite);
        assert_eq!(with_state(|s| s.theta[2] = -0.5), Health::PastBounds);
        assert_eq!(with_state(|s| s.covariance[0][0] = 1e9), Health::PastBounds);
        // A non-finite θ makes the next step re-initialise the estimator.
        let mut controller = healthy();
        let mut state = controller.state();
        state.covariance[1][1] = f64::INFINITY;
        controller.restore(&state);
        controller.next_control_output(0.0, 100.0);
        assert_eq!(controller.health(), Health::Reinitialised);
        controller.next_control_output(0.0, 100.0);
        assert_eq!(controller.health(), Health::Healthy);
    }

    /// An estimate drifted off any motor's model (as a long cruise at the
    /// phase limit leaves it) starts again from θ0, counted, and is no
    /// fault; one inside the bound is left alone.
    #[test]
    fn a_drifted_estimate_starts_again_from_theta0() {
        let config = ControllerConfig::default();
        let drifted_by = |a1: f64| {
            let mut controller = SelfTuningController::new(config).unwrap();
            controller.next_control_output(0.0, 100.0);
            let mut state = controller.state();
            // θ = [-a1, -a2, b0, b1]: a pair far along the direction the
            // drift takes (θ0 + θ1 kept), as closed_loop.rs's 8 ms motor
            // drifted to θ ≈ [−1812, 1811, …].
            state.theta[0] = -a1;
            state.theta[1] = a1 + 1.0;
            controller.restore(&state);
            controller.next_control_output(0.0, 100.0);
            controller
        };
        let restarted = drifted_by(-2100.0);
        assert_eq!(restarted.estimator_resets(), 1);
        assert_eq!(restarted.health(), Health::Healthy);
        let theta0 = SelfTuningController::new(config).unwrap();
        assert_eq!(restarted.theta(), theta0.theta());
        let kept = drifted_by(-A_BOUND * 0.9);
        assert_eq!(kept.estimator_resets(), 0);
        assert!(kept.theta()[0] > 40.0, "{:?}", kept.theta());
    }
}
