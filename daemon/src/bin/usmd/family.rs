//! `usmd reproduce family` as text: one row per motor, the worst of its
//! moves under each controller, then how many motors met each target.

use usmd::reproduce::family::{
    FamilyReport, Outcome, SETTLE_RATIO_TARGET, SINE_RMS_TARGET_COUNTS, Tally,
};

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

pub fn print(report: &FamilyReport) {
    let pid = &report.pid;
    println!(
        "{} motors drawn with seed {}; steps of ±20, ±980, ±10000 counts from 0, a profiled move to 36°, a 10° 1 Hz sine",
        report.summary.motors, report.seed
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
}
