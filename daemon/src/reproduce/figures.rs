//! The reproduction's figures, in the paper's spirit (Figs. 5–10) and for
//! the runs past it. Each function returns a `plot::Figure`; the command
//! line writes them.

use usm_shm_schema::StateSample;
use usm_shm_schema::position::counts_to_deg;

use super::dead_zone::{DeadZoneReport, DeadZoneRun};
use super::standstill::StandstillReport;
use super::thermal::{ControllerRun, ThermalReport};
use crate::offline::StepRun;
use usm_plot::{Figure, Panel, Series};

const TIME: &str = "time since the step command (s)";

/// Seconds since the step was applied (tick 1).
fn seconds(sample: &StateSample) -> f64 {
    (sample.tick as f64 - 1.0) * f64::from(sample.period_ns) * 1e-9
}

fn until(run: &StepRun, limit_s: f64) -> impl Iterator<Item = &StateSample> {
    run.samples.iter().filter(move |s| seconds(s) <= limit_s)
}

fn position_panels(run: &StepRun, limit_s: f64) -> Vec<Panel> {
    let cpr = run.samples.first().map_or(10_000, |s| s.counts_per_rev);
    let position = until(run, limit_s)
        .map(|s| (seconds(s), counts_to_deg(s.position_counts, cpr)))
        .collect();
    let command = until(run, limit_s)
        .map(|s| (seconds(s), counts_to_deg(s.setpoint_counts, cpr)))
        .collect();
    let error = until(run, limit_s)
        .map(|s| (seconds(s), (s.position_counts - s.setpoint_counts) as f64))
        .collect();
    vec![
        Panel::new(
            "rotor position (°)",
            vec![
                Series::line("rotor position", position),
                Series::dashed("command", command),
            ],
        ),
        Panel::new(
            "position - command, detail (counts)",
            vec![Series::line("position error, 1 count = 0.036°", error)],
        )
        .with_range(-6.0, 3.0),
    ]
}

/// Fig. 5: rotor position and command (Kp = 3).
pub fn fig5_position(run: &StepRun, kp: f64) -> Figure {
    Figure {
        title: format!("Fig. 5 — position control, 0.72° to 36°, n=2 m=1 d=1, Kp={kp}"),
        x_label: TIME.to_string(),
        panels: position_panels(run, 0.6),
    }
}

fn phase_panel(run: &StepRun, dead_zone_deg: f64, limit_s: f64) -> Panel {
    let phase = until(run, limit_s)
        .map(|s| (seconds(s), s.phase_deg))
        .collect();
    let edge = |sign: f64| vec![(0.0, sign * dead_zone_deg), (limit_s, sign * dead_zone_deg)];
    Panel::new(
        "phase difference u (°)",
        vec![
            Series::line("phase difference", phase),
            Series::dashed(format!("dead-zone ±{dead_zone_deg}°"), edge(1.0)),
            Series::dashed("", edge(-1.0)),
        ],
    )
}

/// Fig. 6: phase difference (Kp = 3), whole move and the approach.
pub fn fig6_phase(run: &StepRun, dead_zone_deg: f64) -> Figure {
    let mut zoom = phase_panel(run, dead_zone_deg, 0.6);
    zoom.y_range = Some((-15.0, 15.0));
    zoom.y_label = "phase, detail (°)".to_string();
    Figure {
        title: "Fig. 6 — phase difference, n=2 m=1 d=1, Kp=3".to_string(),
        x_label: TIME.to_string(),
        panels: vec![
            phase_panel(run, dead_zone_deg, 0.6).with_range(-95.0, 95.0),
            zoom,
        ],
    }
}

fn theta_series(
    run: &StepRun,
    range: std::ops::Range<usize>,
    name: impl Fn(usize) -> String,
    sign: f64,
) -> Vec<Series> {
    range
        .map(|i| {
            let points = until(run, 0.6)
                .filter(|s| s.theta().len() > i)
                .map(|s| (seconds(s), sign * s.theta()[i]))
                .collect();
            Series::line(name(i), points)
        })
        .collect()
}

/// Fig. 7: identified a_i.
pub fn fig7_a(run: &StepRun) -> Figure {
    let n = run.samples.first().map_or(2, |s| s.model_n as usize);
    Figure {
        title: "Fig. 7 — identified parameters a_i of A = 1 + a1/q + a2/q²".to_string(),
        x_label: TIME.to_string(),
        panels: vec![Panel::new(
            "a_i",
            theta_series(run, 0..n, |i| format!("a{}", i + 1), -1.0),
        )],
    }
}

/// Fig. 8: identified b_i.
pub fn fig8_b(run: &StepRun) -> Figure {
    let (n, len) = run
        .samples
        .first()
        .map_or((2, 4), |s| (s.model_n as usize, s.theta().len()));
    Figure {
        title:
            "Fig. 8 — identified parameters b_i of B = b0 + b1/q (counts per tick per unit of u0)"
                .to_string(),
        x_label: TIME.to_string(),
        panels: vec![Panel::new(
            "b_i",
            theta_series(run, n..len, |i| format!("b{}", i - n), 1.0),
        )],
    }
}

/// Figs. 9–10: Kp = 2 stops in the dead-zone short of the target.
pub fn fig9_10_kp2(run: &StepRun, dead_zone_deg: f64) -> Figure {
    let mut panels = position_panels(run, 0.6);
    let mut phase = phase_panel(run, dead_zone_deg, 0.6);
    phase.y_range = Some((-15.0, 15.0));
    panels.push(phase);
    Figure {
        title: "Figs. 9–10 — Kp=2: the phase falls into the dead-zone one count short".to_string(),
        x_label: TIME.to_string(),
        panels,
    }
}

/// One series of points per run: `value` of each step at the step's time.
fn per_run_points<R>(
    runs: &[R],
    name: impl Fn(&R) -> String,
    values: impl Fn(&R) -> Vec<Option<f64>>,
    every_s: f64,
) -> Vec<Series> {
    runs.iter()
        .map(|run| Series::points(name(run), per_step(values(run).into_iter(), every_s)))
        .collect()
}

fn counts(values: &[i64]) -> Vec<Option<f64>> {
    values.iter().map(|&v| Some(v as f64)).collect()
}

fn per_step(values: impl Iterator<Item = Option<f64>>, every_s: f64) -> Vec<(f64, f64)> {
    values
        .enumerate()
        .filter_map(|(i, v)| v.map(|v| (i as f64 * every_s, v)))
        .collect()
}

/// Ten minutes of steps on a heating motor.
pub fn thermal(report: &ThermalReport) -> Figure {
    let every = report.step_every_s;
    let name = |r: &ControllerRun| r.name.clone();
    let response = per_run_points(&report.runs, name, |r| r.response_times_s.clone(), every);
    let errors = per_run_points(
        &report.runs,
        name,
        |r| counts(&r.final_errors_counts),
        every,
    );
    let trace = &report.trace;
    Figure {
        title: format!(
            "Heating stator: steps 20 and 1000 counts in turn every {every:.3} s for {:.0} s",
            report.duration_s
        ),
        x_label: "time (s)".to_string(),
        panels: vec![
            Panel::new("response time (s)", response),
            Panel::new("final error (counts)", errors),
            Panel::new(
                "stator rise (K), dead-zone (°×10)",
                vec![
                    Series::line(
                        "temperature rise (K)",
                        trace.iter().map(|p| (p.time_s, p.rise_k)).collect(),
                    ),
                    Series::line(
                        "dead-zone × 10 (°)",
                        trace
                            .iter()
                            .map(|p| (p.time_s, 10.0 * p.dead_zone_deg))
                            .collect(),
                    ),
                ],
            ),
            Panel::new(
                "max speed (°/s)",
                vec![Series::line(
                    "speed at 90°",
                    trace
                        .iter()
                        .map(|p| (p.time_s, p.max_speed_deg_per_s))
                        .collect(),
                )],
            ),
        ],
    }
}

/// A wide dead-zone: fixed Kp against learning, step by step over the run.
pub fn dead_zone_steps(report: &DeadZoneReport, every_s: f64) -> Figure {
    let name = |r: &DeadZoneRun| r.name.clone();
    let errors = per_run_points(
        &report.runs,
        name,
        |r| counts(&r.final_errors_counts),
        every_s,
    );
    let overshoots = per_run_points(
        &report.runs,
        name,
        |r| counts(&r.overshoots_counts),
        every_s,
    );
    Figure {
        title: format!(
            "Dead-zone {:.1}° ({}x the calibrated one): steps 20 and 1000 counts in turn",
            report.dead_zone_deg,
            report.dead_zone_deg / report.calibrated_dead_zone_deg
        ),
        x_label: "time of the step (s)".to_string(),
        panels: vec![
            Panel::new("final error of each step (counts)", errors),
            Panel::new("overshoot of each step (counts)", overshoots).with_range(-0.5, 3.0),
        ],
    }
}

/// A wide dead-zone: the first step's approach, and the estimate learning.
pub fn dead_zone_approach(dead_zone_deg: f64, fixed: &StepRun, learning: &StepRun) -> Figure {
    let approach = |run: &StepRun| -> Vec<(f64, f64)> {
        until(run, 0.6)
            .map(|s| (seconds(s), (s.position_counts - s.setpoint_counts) as f64))
            .collect()
    };
    Figure {
        title: format!(
            "Dead-zone {dead_zone_deg:.1}°: the first step, from a controller that knows nothing of it"
        ),
        x_label: TIME.to_string(),
        panels: vec![
            Panel::new(
                "position - command (counts)",
                vec![
                    Series::line("fixed Kp = 3", approach(fixed)),
                    Series::dashed("dead-zone learning", approach(learning)),
                ],
            )
            .with_range(-8.0, 3.0),
            Panel::new(
                "learned dead-zone (°)",
                vec![Series::line(
                    "estimate added to the phase while off target",
                    until(learning, 0.6)
                        .map(|s| (seconds(s), s.dead_zone_estimate_deg))
                        .collect(),
                )],
            ),
        ],
    }
}

/// Ten minutes at rest: trace(P) over the whole run.
pub fn standstill_trace(report: &StandstillReport) -> Figure {
    let trace = report
        .p_trace_per_second
        .iter()
        .enumerate()
        .map(|(second, trace)| (second as f64, trace.max(1e-12).log10()))
        .collect();
    let end = report.p_trace_per_second.len() as f64;
    let bound = vec![
        (0.0, report.p_trace_bound.log10()),
        (end, report.p_trace_bound.log10()),
    ];
    Figure {
        title: format!(
            "{:.0} s at rest between two steps: trace(P), sampled once a second",
            report.rest_s
        ),
        x_label: "time (s)".to_string(),
        panels: vec![Panel::new(
            "log10 trace(P)",
            vec![
                Series::line("trace(P)", trace),
                Series::dashed("bound: at rest P is reset to P0 here", bound),
            ],
        )],
    }
}

/// Ten minutes at rest: the step before and the step after, overlaid.
pub fn standstill_steps(report: &StandstillReport) -> Figure {
    let window = |points: &[(f64, f64)]| {
        points
            .iter()
            .copied()
            .filter(|p| p.0 <= 0.6)
            .collect::<Vec<_>>()
    };
    Figure {
        title: format!(
            "The step before and after {:.0} s at rest (980 counts each)",
            report.rest_s
        ),
        x_label: TIME.to_string(),
        panels: vec![
            Panel::new(
                "position - target (counts)",
                vec![
                    Series::line("step before the rest", window(&report.first_error)),
                    Series::dashed("step after the rest", window(&report.after_rest_error)),
                ],
            )
            .with_range(-6.0, 3.0),
        ],
    }
}
