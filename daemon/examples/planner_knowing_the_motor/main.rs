//! What a controller that knew the motor could do on the family: a bound
//! for the default configuration's figures, not a controller to run. On a
//! held target it plans each tick on its own copy of the simulated motor,
//! driven by the phases it applied; on a moving reference it leaves the
//! drive to the default controller (docs/reproduction.md §5, "a planner
//! that knows the motor"). Told less, it shows what such a planner would
//! need a controller to identify.
//!
//! `cargo run --release -p usmd --example planner_knowing_the_motor --
//! [--lag-factor F] [--dead-zone-offset-deg D] [--load-unknown] [--grid]
//! [SEED…]` (default: the exact motor, on the family's seed and seeds
//! 1–4, about 3 s). `--lag-factor`, `--dead-zone-offset-deg` and
//! `--load-unknown` put the copy's model off the motor's; `--grid` gives
//! it the lag and the move's top speed, and 925 copies of load and
//! dead-zone for the readings to choose from (about four minutes). A copy
//! put off is kept inside the count the encoder reads (widened by three
//! times the encoder's noise), as an observer would keep it.

mod models;
mod planner;

use std::io::Write;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use usm_control::{ControllerConfig, SelfTuningController};
use usmd::reproduce::family::{FAMILY_SEED, MOVE_TO_COUNTS, Member, Outcome, members, outcome};

use models::Knowledge;
use planner::Planner;

/// What `outcome` missed on one motor, in the report's words.
fn misses(member: &Member, outcome: &Outcome) -> Vec<String> {
    let mut missed = Vec::new();
    for step in &outcome.steps {
        let judged = member.judge_step(
            step.to_counts,
            step.final_error_counts,
            step.overshoot_counts,
            step.settle_s,
        );
        if judged.final_error {
            missed.push(format!(
                "{}: error {}",
                step.to_counts, step.final_error_counts
            ));
        }
        if judged.overshoot {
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
    let judged = member.judge_step(
        MOVE_TO_COUNTS,
        profiled.final_error_counts,
        profiled.overshoot_counts,
        None,
    );
    if judged.final_error || judged.overshoot {
        missed.push(format!(
            "profiled move: error {}, overshoot {}",
            profiled.final_error_counts, profiled.overshoot_counts
        ));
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

/// The knowledge and the seeds the command line asks for.
fn arguments() -> Result<(Knowledge, Vec<u64>)> {
    let (mut lag_factor, mut dead_zone_offset_deg, mut load_known) = (1.0, 0.0, true);
    let (mut off, mut grid, mut seeds) = (false, false, Vec::new());
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut number = |what: &str| -> Result<f64> {
            let text = args.next().with_context(|| format!("{arg} needs {what}"))?;
            text.parse::<f64>()
                .ok()
                .filter(|value| value.is_finite())
                .with_context(|| format!("{arg} {text}: give {what}"))
        };
        match arg.as_str() {
            "--lag-factor" => {
                lag_factor = number("a factor > 0, e.g. 1.02")?;
                if lag_factor <= 0.0 {
                    bail!("--lag-factor {lag_factor}: give a factor > 0, e.g. 1.02");
                }
                off = true;
            }
            "--dead-zone-offset-deg" => {
                dead_zone_offset_deg = number("degrees, e.g. -0.5")?;
                off = true;
            }
            "--load-unknown" => {
                load_known = false;
                off = true;
            }
            "--grid" => grid = true,
            seed => seeds.push(seed.parse().with_context(|| {
                format!("{seed}: options are --lag-factor, --dead-zone-offset-deg, --load-unknown and --grid; seeds are whole numbers (as `usmd reproduce family --seed` takes)")
            })?),
        }
    }
    if grid && off {
        bail!(
            "--grid finds the load and dead-zone itself: give it alone, or the other options without it"
        );
    }
    let knowledge = match (grid, off) {
        (true, _) => Knowledge::Grid,
        (false, true) => Knowledge::Off {
            lag_factor,
            dead_zone_offset_deg,
            load_known,
        },
        (false, false) => Knowledge::Exact,
    };
    if seeds.is_empty() {
        seeds = vec![FAMILY_SEED, 1, 2, 3, 4];
    }
    Ok((knowledge, seeds))
}

fn run() -> Result<()> {
    let (knowledge, seeds) = arguments()?;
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
            let planned = outcome(&member, || Ok(Planner::new(member.motor, knowledge)?))?;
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
