//! `usmd reproduce family`: the run the flags ask for, and the report as
//! text: one row per motor, the worst of its moves under each controller,
//! then how many motors met each target.

use std::path::PathBuf;

use anyhow::Result;
use usm_control::ControllerConfig;
use usm_control::motor::is_fraction_of_count;
use usmd::reproduce::family::{
    self, FamilyReport, Outcome, OvershootByLoad, SETTLE_RATIO_TARGET, SINE_RMS_TARGET_COUNTS,
    Tally,
};
use usmd::reproduce::family_starts::{self, StartsReport, StartsTally};

/// `--start-fraction`: a fraction of a count in [0, 1).
pub fn parse_start_fraction(text: &str) -> Result<f64, String> {
    text.parse::<f64>()
        .ok()
        .filter(|&fraction| is_fraction_of_count(fraction))
        .ok_or_else(|| format!("'{text}' is not a fraction of a count in [0, 1), e.g. 0.1"))
}

/// Runs the family from `start_fraction` (or, `every_start`, from each of
/// the starts, summary only), printing it as JSON or text and writing it
/// into `out` if given.
pub fn run(
    base: &ControllerConfig,
    seed: u64,
    start_fraction: f64,
    every_start: bool,
    out: Option<PathBuf>,
    json: bool,
) -> Result<()> {
    if every_start {
        let report = family_starts::reproduce(base, seed)?;
        if json {
            println!("{}", serde_json::to_string(&report)?);
        } else {
            print_starts(&report);
        }
        return Ok(());
    }
    if let Some(dir) = &out {
        crate::family_out::prepare(dir)?;
    }
    let report = family::reproduce(base, seed, start_fraction)?;
    let line = serde_json::to_string(&report)?;
    let written = match &out {
        Some(dir) => crate::family_out::write(&report, &line, dir)?,
        None => Vec::new(),
    };
    if json {
        println!("{line}");
    } else {
        print(&report);
        for path in written {
            println!("wrote {}", path.display());
        }
    }
    Ok(())
}

fn print_starts(report: &StartsReport) {
    let starts: Vec<String> = report
        .start_fractions_of_count
        .iter()
        .map(|fraction| fraction.to_string())
        .collect();
    println!(
        "{} motors drawn with seed {}, each rotor starting {} of a count into its first count",
        report.motors,
        report.seed,
        starts.join(", ")
    );
    for (name, tally) in [
        ("default", &report.default),
        ("PID", &report.pid),
        ("paper", &report.paper),
    ] {
        print_starts_tally(name, tally, report.motors);
    }
    print_overshoot_by_load(
        [&report.default, &report.pid, &report.paper].map(|tally| tally.overshoot_by_load),
        " from all starts",
    );
}

fn print_starts_tally(name: &str, tally: &StartsTally, motors: usize) {
    let by_start: Vec<String> = tally.all_by_start.iter().map(usize::to_string).collect();
    let missing: Vec<String> = tally.missing.iter().map(usize::to_string).collect();
    println!(
        "{name:<12} all targets from each start {}; from every start {}/{motors} (missing: {})",
        by_start.join(" "),
        tally.all_from_every_start,
        if missing.is_empty() {
            "none".to_string()
        } else {
            missing.join(" ")
        }
    );
}

/// Worst |final error|, worst overshoot, worst 980-count settle ratio, sine
/// RMS; a `*` after the cell when a target was missed.
fn cell(outcome: &Outcome) -> String {
    let error = outcome.worst_error_counts();
    let overshoot = outcome.worst_overshoot_counts();
    let ratio = outcome
        .settle_ratio_980
        .map_or("never".to_string(), |r| format!("{r:.2}"));
    let rms = outcome
        .sine
        .rms_counts
        .map_or("—".to_string(), |r| format!("{r:.2}"));
    let mark = if outcome.met.all() { ' ' } else { '*' };
    format!("{error:>3} {overshoot:>3} {ratio:>5} {rms:>5}{mark}")
}

fn tally(name: &str, tally: &Tally, motors: usize) {
    println!(
        "{name:<12} final error {}/{motors}, overshoot {}/{motors}, settle {}/{motors}, sine {}/{motors}; all targets {}/{motors}",
        tally.final_error, tally.overshoot, tally.settle, tally.sine, tally.all
    );
}

fn print(report: &FamilyReport) {
    let pid = &report.pid;
    println!(
        "{} motors drawn with seed {}, each rotor starting {} of a count into its first count; steps of ±20, ±980, ±10000 counts from 0, a profiled move to 36°, a 10° 1 Hz sine",
        report.summary.motors, report.seed, report.start_fraction_of_count
    );
    println!(
        "PID tuned on the nominal motor: kp={} ki={} kd={}",
        pid.kp_deg_per_count, pid.ki_deg_per_count_s, pid.kd_deg_s_per_count
    );
    println!(
        "each controller: worst |final error|, worst overshoot (counts), worst settle/bound on 980 counts (target ≤ {SETTLE_RATIO_TARGET}), sine RMS (target ≤ {SINE_RMS_TARGET_COUNTS}); * = a target missed"
    );
    println!(
        "{:>2} {:<42} {:>5} {:>4} {:>4} {:>5} {:>5} {:>3}  {:<20} {:<20} {:<20}",
        "#",
        "motor",
        "°/s",
        "dz°",
        "lag",
        "load",
        "noise",
        "hot",
        "default",
        "PID (nominal)",
        "paper"
    );
    for result in &report.members {
        let motor = &result.member.motor;
        println!(
            "{:>2} {:<42} {:>5.0} {:>4.1} {:>4.1} {:>+5.2} {:>5.2} {:>3}  {:<20} {:<20} {:<20}",
            result.member.index,
            result.member.label,
            motor.max_speed_deg_per_s,
            motor.dead_zone_deg,
            motor.lag_ms,
            motor.load_fraction,
            motor.encoder_noise_counts,
            if motor.thermal_drift { "yes" } else { "no" },
            cell(&result.default),
            cell(&result.pid),
            cell(&result.paper),
        );
    }
    let summary = &report.summary;
    tally("default", &summary.default, summary.motors);
    tally("PID", &summary.pid, summary.motors);
    tally("paper", &summary.paper, summary.motors);
    print_overshoot_by_load(
        [&summary.default, &summary.pid, &summary.paper].map(|tally| tally.overshoot_by_load),
        "",
    );
}

/// The moves of each controller (default, PID, paper) passing the
/// overshoot target, apart by whether a load helps them.
fn print_overshoot_by_load(by_controller: [OvershootByLoad; 3], over: &str) {
    for (name, by_load) in ["default", "PID", "paper"].into_iter().zip(by_controller) {
        println!(
            "{name:<12} moves passing the overshoot target{over}: {} of {} a load helps, {} of {} others",
            by_load.aided.missed, by_load.aided.moves, by_load.others.missed, by_load.others.moves
        );
    }
}
