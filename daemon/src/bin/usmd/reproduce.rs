//! `usmd reproduce …`: the paper's results next to ours.

use anyhow::Result;
use serde::Serialize;
use usmd::config::Config;
use usmd::reproduce::{PERIOD_NS, dead_zone, family, kp, standstill, table2, thermal, tracking};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub what: What,
    /// TOML file whose [controller] and [motor] sections replace the
    /// defaults (the paper's runs still set n, m, d, Kp and the u0 history).
    #[arg(long, global = true, value_name = "FILE")]
    pub config: Option<std::path::PathBuf>,
}

#[derive(Debug, clap::Subcommand)]
pub enum What {
    /// Table 2: response time of the 0.72° → 36° step for eleven (n, m, d).
    Table2 {
        /// Print {"rows": […]} as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Figs. 9–10: Kp = 2 stalls in the dead-zone, Kp = 3 reaches the target.
    Kp {
        #[arg(long)]
        json: bool,
    },
    /// Ten minutes of steps while the stator heats: self-tuning against a
    /// PID tuned on the cold motor.
    Thermal {
        #[arg(long)]
        json: bool,
        /// Length of the run.
        #[arg(long, default_value = "600s", value_parser = usm_shm_schema::cli::parse_duration, allow_hyphen_values = true)]
        duration: std::time::Duration,
    },
    /// Following a sine, 1–30° at 0.2–5 Hz: self-tuning with feed-forward
    /// against the PID baseline and the paper as printed.
    Tracking {
        #[arg(long)]
        json: bool,
    },
    /// One configuration on a family of motors (speed, dead-zone, lag, load,
    /// noise, heat, a USR60-class motor): the default against the PID tuned
    /// on the nominal motor and the paper.
    Family {
        /// Print the report as one line of JSON (and nothing else).
        #[arg(long)]
        json: bool,
        /// Seed the family is drawn with.
        #[arg(long, default_value_t = family::FAMILY_SEED, allow_negative_numbers = true)]
        seed: u64,
        /// Also write into DIR (made if missing) family.json, the JSON of
        /// --json, and heat maps of the settle ratio and the overshoot,
        /// family-settle.svg/.png and family-overshoot.svg/.png.
        #[arg(long, value_name = "DIR")]
        out: Option<std::path::PathBuf>,
        /// Where inside its first count every rotor starts, a fraction of
        /// a count in [0, 1) (the encoder does not show it).
        #[arg(long, value_name = "FRACTION", default_value_t = family::MID_COUNT,
              allow_negative_numbers = true, value_parser = crate::family::parse_start_fraction)]
        start_fraction: f64,
        /// Run the family from 0.1, 0.3, 0.5, 0.7 and 0.9 of a count and
        /// say how many motors meet every target from each start and from
        /// every start (summary only).
        #[arg(long, conflicts_with_all = ["out", "start_fraction"])]
        every_start: bool,
    },
    /// Every figure of docs/reproduction.md but the family's heat maps
    /// (which family --out DIR draws), as PNG files in DIR.
    Figures {
        #[arg(long, value_name = "DIR")]
        out: std::path::PathBuf,
    },
    /// Ten minutes at rest between two identical steps: trace(P) stays bounded.
    Standstill {
        #[arg(long)]
        json: bool,
        /// Length of the rest.
        #[arg(long, default_value = "600s", value_parser = usm_shm_schema::cli::parse_duration, allow_hyphen_values = true)]
        rest: std::time::Duration,
    },
    /// A motor with four times the dead-zone: fixed Kp against dead-zone learning.
    DeadZone {
        #[arg(long)]
        json: bool,
        /// Length of the run.
        #[arg(long, default_value = "60s", value_parser = usm_shm_schema::cli::parse_duration, allow_hyphen_values = true)]
        duration: std::time::Duration,
    },
}

pub fn run(args: Args) -> Result<()> {
    let config = match &args.config {
        Some(path) => Config::load(path)?,
        None => Config::default(),
    };
    let motor = config.motor;
    let base = config.controller;
    match args.what {
        What::Table2 { json } => {
            print_report(&table2::reproduce(motor, &base)?, json, print_table2)
        }
        What::Kp { json } => {
            let cases = [kp::case(motor, &base, 3.0)?, kp::case(motor, &base, 2.0)?];
            print_report(&serde_json::json!({ "cases": cases }), json, |_| {
                print_kp(&cases, motor.dead_zone_deg)
            })
        }
        What::Thermal { json, duration } => {
            let report = thermal::reproduce(motor, &base, ticks_in(duration))?;
            print_report(&report, json, print_thermal)
        }
        What::Tracking { json } => {
            let report = tracking::reproduce(motor, &base)?;
            print_report(&report, json, print_tracking)
        }
        What::Family {
            json,
            seed,
            out,
            start_fraction,
            every_start,
        } => crate::family::run(&base, seed, start_fraction, every_start, out, json),
        What::Figures { out } => crate::figures::write_all(motor, &base, &out),
        What::Standstill { json, rest } => {
            let report = standstill::reproduce(motor, base, ticks_in(rest))?;
            print_report(&report, json, print_standstill)
        }
        What::DeadZone { json, duration } => {
            let report = dead_zone::reproduce(motor, &base, ticks_in(duration))?;
            print_report(&report, json, print_dead_zone)
        }
    }
}

/// Control periods in `duration`, whole ones.
fn ticks_in(duration: std::time::Duration) -> u64 {
    (duration.as_nanos() / u128::from(PERIOD_NS)) as u64
}

/// `report` as one line of JSON with --json, else as text for a person.
fn print_report<T: Serialize>(report: &T, json: bool, as_text: impl FnOnce(&T)) -> Result<()> {
    if json {
        println!("{}", serde_json::to_string(report)?);
    } else {
        as_text(report);
    }
    Ok(())
}

fn print_tracking(report: &tracking::TrackingReport) {
    let pid = &report.pid;
    println!(
        "sine about 0.72°, error = reference − position from the second period on (counts); PID kp={} ki={} kd={}; motor top speed {}°/s",
        pid.kp_deg_per_count,
        pid.ki_deg_per_count_s,
        pid.kd_deg_s_per_count,
        report.motor_max_speed_deg_per_s
    );
    println!(
        "{:>6}  {:>6}  {:>10}  {:>18}  {:>18}  {:>18}",
        "A (°)", "f (Hz)", "peak °/s", "self-tuning rms/max", "PID rms/max", "paper rms/max"
    );
    let cell = |t: &tracking::Tracked| match t.rms_counts {
        Some(rms) => format!("{rms:.2} / {:.1}", t.max_counts),
        None => "—".to_string(),
    };
    for row in &report.rows {
        println!(
            "{:>6}  {:>6}  {:>10.1}  {:>18}  {:>18}  {:>18}{}",
            row.amplitude_deg,
            row.frequency_hz,
            row.peak_speed_deg_per_s,
            cell(&row.self_tuning),
            cell(&row.pid),
            cell(&row.paper),
            if row.peak_speed_deg_per_s > report.motor_max_speed_deg_per_s {
                "   above the motor's top speed"
            } else {
                ""
            }
        );
    }
}

fn print_kp(cases: &[kp::KpCase], dead_zone_deg: f64) {
    println!("0.72° → 36° (20 → 1000 counts), n=2 m=1 d=1, dead-zone {dead_zone_deg}°");
    println!(
        "{:>4}  {:>14}  {:>9}  {:>11}  {:>14}  {:>11}",
        "Kp", "response (s)", "overshoot", "final error", "final position", "final phase"
    );
    for c in cases {
        println!(
            "{:>4}  {:>14}  {:>9}  {:>11}  {:>14}  {:>9.2}°{}",
            c.kp,
            c.response_time_s
                .map_or("never".to_string(), |t| format!("{t:.4}")),
            c.overshoot_counts,
            c.final_error_counts,
            c.final_position_counts,
            c.final_phase_deg,
            if c.final_phase_in_dead_zone {
                " (in the dead-zone)"
            } else {
                ""
            }
        );
    }
    println!(
        "paper: Kp = 3 tracks with zero error (Fig. 5); Kp = 2 stops short, phase ≈ 0 in the dead-zone (Figs. 9–10)"
    );
}

fn print_standstill(report: &standstill::StandstillReport) {
    let line = |name: &str, m: &usmd::offline::StepMetrics| {
        println!(
            "{name:<22} {} → {} counts: response {}  overshoot {} counts  final error {} counts",
            m.from_counts,
            m.to_counts,
            m.response_time_s
                .map_or("never".to_string(), |t| format!("{t:.4} s")),
            m.overshoot_counts,
            m.final_error_counts
        );
    };
    println!("{:.0} s at rest between two 980-count steps", report.rest_s);
    line("before the rest", &report.first);
    line("after the rest", &report.after_rest);
    println!(
        "trace(P): bound {:.0}, max during the rest {:.1}, at its end {:.1}; P reset to P0 {} times; non-finite resets {}",
        report.p_trace_bound,
        report.p_trace_max_during_rest,
        report.p_trace_at_end_of_rest,
        report.covariance_resets,
        report.estimator_resets
    );
    println!(
        "θ before the rest {:?}\nθ after the rest  {:?}",
        report.theta_before_rest, report.theta_after_rest
    );
}

fn print_dead_zone(report: &dead_zone::DeadZoneReport) {
    println!(
        "dead-zone {:.1}° ({}× the calibrated {:.1}°), steps 20 ↔ 1000 counts every 0.512 s",
        report.dead_zone_deg,
        dead_zone::WIDENING,
        report.calibrated_dead_zone_deg
    );
    for run in &report.runs {
        let s = &run.summary;
        println!(
            "{:<40} steps {:>4}  final error: worst {} counts, {} steps off  overshoot: worst {} counts, {} steps  response median {:.4} s",
            run.name,
            s.steps,
            s.final_error_max_abs_counts,
            s.steps_with_final_error,
            s.overshoot_max_counts,
            s.steps_with_overshoot,
            s.response_median_s
        );
    }
}

fn print_thermal(report: &thermal::ThermalReport) {
    let last = report.trace.last();
    println!(
        "{:.0} s of steps 20 ↔ 1000 counts every {:.3} s; stator +{:.1} K at the end (max speed {:.0} → {:.0} °/s, dead-zone {:.2} → {:.2}°)",
        report.duration_s,
        report.step_every_s,
        last.map_or(0.0, |p| p.rise_k),
        report.motor.max_speed_deg_per_s,
        last.map_or(0.0, |p| p.max_speed_deg_per_s),
        report.motor.dead_zone_deg,
        last.map_or(0.0, |p| p.dead_zone_deg),
    );
    println!(
        "PID tuned on the cold motor ({} candidates): kp {} °/count, ki {} °/(count·s), kd {} °·s/count, cold response {:.4} s",
        report.pid.candidates_tried,
        report.pid.kp_deg_per_count,
        report.pid.ki_deg_per_count_s,
        report.pid.kd_deg_s_per_count,
        report.pid.cold_response_s
    );
    println!(
        "{:<46} {:>5} {:>9} {:>9} {:>9} {:>9} {:>10} {:>12}",
        "controller", "steps", "min (s)", "median", "max", "spread", "overshoot", "final error"
    );
    for run in &report.runs {
        let s = &run.summary;
        println!(
            "{:<46} {:>5} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>4} ({:>3}) {:>5} ({:>4})",
            run.name,
            s.steps,
            s.response_min_s,
            s.response_median_s,
            s.response_max_s,
            s.response_spread_s,
            s.overshoot_max_counts,
            s.steps_with_overshoot,
            s.final_error_max_abs_counts,
            s.steps_with_final_error,
        );
    }
    println!(
        "(overshoot: worst counts (steps with any); final error: worst |counts| (steps with any); unsettled steps count as never)"
    );
}

fn print_table2(table: &table2::Table2) {
    println!(
        "Table 2, 0.72° → 36°, Kp = 3, λ = 1, ρ = 0.99, eq. (3) as printed (u0-history=commanded)"
    );
    println!(
        "{:>2} {:>2} {:>2}  {:>9}  {:>9}  {:>6}  {:>9}  {:>11}",
        "n", "m", "d", "paper (s)", "ours (s)", "ratio", "overshoot", "final error"
    );
    for r in &table.rows {
        println!(
            "{:>2} {:>2} {:>2}  {:>9.4}  {:>9}  {:>6}  {:>9}  {:>11}",
            r.n,
            r.m,
            r.d,
            r.paper_s,
            r.response_time_s
                .map_or("never".to_string(), |t| format!("{t:.4}")),
            r.ratio.map_or("-".to_string(), |v| format!("{v:.3}")),
            r.overshoot_counts,
            r.final_error_counts
        );
    }
    println!(
        "mean |ours − paper|/paper = {:.1} %; n = 1 rows are {:.2}–{:.2}× the (2, 1, 1) time",
        table.mean_relative_difference * 100.0,
        table.n1_slowdown_min,
        table.n1_slowdown_max
    );
}
