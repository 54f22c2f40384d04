//! What a controller that knew the motor could do on the family: a bound
//! for the default configuration's figures, not a controller to run. On a
//! held target it plans each tick on its own copy of the simulated motor
//! (the same parameters, driven by the same phases, so it knows the
//! rotor's angle inside a count and its speed); on a moving reference it
//! leaves the drive to the default controller (docs/reproduction.md §5,
//! "a planner that knows the motor").
//!
//! `cargo run --release -p usmd --example planner_knowing_the_motor [SEED…]`
//! (default: the family's seed and seeds 1–4).

use std::io::Write;
use std::process::ExitCode;

use anyhow::Result;
use usm_control::motor::{MotorParams, SimulatedMotor};
use usm_control::{
    ControlOutput, ControllerConfig, DriveCommand, Health, PositionController,
    SelfTuningController, Telemetry,
};
use usmd::offline::scenario::ScenarioError;
use usmd::reproduce::family::{FAMILY_SEED, Member, Outcome, members, outcome};
use usmd::reproduce::table2::ReproduceError;

const PERIOD_S: f64 = 1.024e-3;
/// Phases tried each tick, degrees apart.
const PHASE_STEP_DEG: f64 = 0.25;
/// The rest point is aimed this far inside the target's count, counts.
const EDGE_COUNTS: f64 = 0.03;

struct Planner {
    motor: SimulatedMotor,
    /// Drives moving references, and answers what the loop asks of a controller.
    fallback: SelfTuningController,
    /// The phase applied since the last tick.
    applied_deg: f64,
}

impl Planner {
    fn new(params: MotorParams) -> Result<Planner, ReproduceError> {
        let motor = SimulatedMotor::new(MotorParams {
            initial_position_counts: 0,
            ..params
        })
        .map_err(ScenarioError::from)?;
        Ok(Planner {
            motor,
            fallback: SelfTuningController::new(ControllerConfig::default())?,
            applied_deg: 0.0,
        })
    }

    /// Where the rotor comes to rest, counts, driven at `phase_deg` for one
    /// tick and then let coast (first-order: ω·τ on, less the holding
    /// speed's share, at which the stator holds it).
    fn rest_after(&self, phase_deg: f64) -> f64 {
        let mut motor = self.motor.clone();
        motor.advance(PERIOD_S, drive(phase_deg));
        let params = motor.params();
        let counts_per_deg = f64::from(params.counts_per_rev) / 360.0;
        let speed = motor.speed_deg_per_s() * counts_per_deg;
        let hold = params.hold_speed_deg_per_s * counts_per_deg;
        let coast = (speed.abs() - hold).max(0.0) * params.lag_ms * 1e-3;
        motor.angle_counts() + speed.signum() * coast
    }

    /// The strongest phase towards the target's count whose rest stays in
    /// it, or against the motion where the drive off would carry past.
    fn plan(&self, setpoint_counts: f64) -> f64 {
        let (low, high) = (
            setpoint_counts + EDGE_COUNTS,
            setpoint_counts + 1.0 - EDGE_COUNTS,
        );
        let coasting = self.rest_after(0.0);
        if (low..=high).contains(&coasting) {
            return 0.0;
        }
        let direction = if coasting < low { 1.0 } else { -1.0 };
        let steps = (90.0 / PHASE_STEP_DEG) as u32;
        (1..=steps)
            .rev()
            .map(|step| direction * f64::from(step) * PHASE_STEP_DEG)
            .find(|&phase_deg| {
                let rest = self.rest_after(phase_deg);
                if direction > 0.0 {
                    rest <= high
                } else {
                    rest >= low
                }
            })
            .unwrap_or(0.0)
    }
}

fn drive(phase_deg: f64) -> DriveCommand {
    DriveCommand {
        enabled: true,
        phase_deg,
    }
}

impl PositionController for Planner {
    fn step(&mut self, position_counts: f64, setpoint_counts: f64) -> ControlOutput {
        self.step_along(position_counts, setpoint_counts, false)
    }

    fn step_along(
        &mut self,
        position_counts: f64,
        setpoint_counts: f64,
        moving: bool,
    ) -> ControlOutput {
        self.motor.advance(PERIOD_S, drive(self.applied_deg));
        let output = if moving {
            self.fallback
                .step_along(position_counts, setpoint_counts, true)
        } else {
            let phase_deg = self.plan(setpoint_counts);
            ControlOutput {
                u0: phase_deg,
                phase_deg,
                innovation: 0.0,
            }
        };
        self.applied_deg = output.phase_deg;
        output
    }

    fn observe(&mut self, position_counts: f64) {
        self.motor.advance(PERIOD_S, DriveCommand::OFF);
        self.applied_deg = 0.0;
        self.fallback.observe(position_counts);
    }

    fn health(&self) -> Health {
        Health::Healthy
    }

    fn telemetry(&self) -> Telemetry {
        self.fallback.telemetry()
    }
}

/// What `outcome` missed on one motor, in the report's words.
fn misses(member: &Member, outcome: &Outcome) -> Vec<String> {
    let (error_allowed, overshoot_allowed) = if member.noisy() { (1, 2) } else { (0, 0) };
    let mut missed = Vec::new();
    for step in &outcome.steps {
        if step.final_error_counts.abs() > error_allowed {
            missed.push(format!(
                "{}: error {}",
                step.to_counts, step.final_error_counts
            ));
        }
        if step.overshoot_counts > overshoot_allowed {
            missed.push(format!(
                "{}: overshoot {}",
                step.to_counts, step.overshoot_counts
            ));
        }
    }
    if !outcome.met.settle {
        missed.push("settle".into());
    }
    if !outcome.met.sine {
        missed.push("sine".into());
    }
    let profiled = &outcome.profiled;
    if profiled.final_error_counts.abs() > error_allowed
        || profiled.overshoot_counts > overshoot_allowed
    {
        missed.push("profiled move".into());
    }
    missed
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("planner_knowing_the_motor: {error:#}");
            ExitCode::from(2)
        }
    }
}

fn run() -> Result<()> {
    let seeds: Vec<u64> = match std::env::args().skip(1).map(|arg| arg.parse()).collect() {
        Ok(seeds) if Vec::is_empty(&seeds) => vec![FAMILY_SEED, 1, 2, 3, 4],
        Ok(seeds) => seeds,
        Err(_) => {
            anyhow::bail!("seeds are whole numbers (as `usmd reproduce family --seed` takes)")
        }
    };
    let mut out = std::io::stdout().lock();
    let mut totals = [0usize; 2];
    for seed in seeds {
        let name = if seed == FAMILY_SEED {
            "the family's seed".to_string()
        } else {
            format!("seed {seed}")
        };
        let mut met = [0usize; 2];
        for member in members(seed) {
            let planned = outcome(&member, || Planner::new(member.motor))?;
            let default = outcome(&member, || {
                Ok(SelfTuningController::new(ControllerConfig::default())?)
            })?;
            met[0] += usize::from(planned.met.all());
            met[1] += usize::from(default.met.all());
            let missed = misses(&member, &planned);
            if !missed.is_empty() {
                writeln!(
                    out,
                    "  {name}, motor {}: {}",
                    member.index,
                    missed.join(", ")
                )?;
            }
        }
        writeln!(
            out,
            "{name}: all targets on {} motors planned, {} under the default",
            met[0], met[1]
        )?;
        totals = [totals[0] + met[0], totals[1] + met[1]];
    }
    writeln!(
        out,
        "summed: {} planned, {} under the default",
        totals[0], totals[1]
    )?;
    Ok(())
}
