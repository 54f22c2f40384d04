//! The figures of `usmd reproduce family`: heat maps of the settle ratio
//! and of the overshoot, one row per motor and one column per controller,
//! with the cells that miss a target outlined.

use usm_plot::{Cell, HeatMap, HeatRow, LabelColumn, RGBColor, Scale};

use super::family::{
    FamilyReport, Member, Outcome, RANDOM_MEMBERS, SETTLE_RATIO_TARGET, SINE_RMS_TARGET_COUNTS,
    Tally,
};

/// Green up to the target, then orange to red.
const GOOD: RGBColor = RGBColor(0, 104, 55);
const GOOD_EDGE: RGBColor = RGBColor(166, 217, 106);
const BAD_EDGE: RGBColor = RGBColor(254, 224, 139);
const BAD: RGBColor = RGBColor(244, 109, 67);
const WORST: RGBColor = RGBColor(165, 0, 38);
const NEVER: RGBColor = RGBColor(100, 100, 100);

/// Ratios at and past this take the scale's last colour.
const RATIO_TOP: f64 = 4.0;
/// Overshoots at and past this (counts) take the scale's last colour.
const OVERSHOOT_TOP_COUNTS: f64 = 50.0;

const LABEL_COLUMNS: [(&str, bool); 8] = [
    ("#", true),
    ("motor", false),
    ("°/s", true),
    ("dead-zone °", true),
    ("lag ms", true),
    ("load %", true),
    ("noise", true),
    ("thermal", false),
];

/// What the figures say of a motor, one entry per label column: index,
/// name, top speed, dead-zone, lag, load, encoder noise, thermal drift.
pub fn row_labels(member: &Member) -> Vec<String> {
    let motor = &member.motor;
    let load_percent = motor.load_fraction * 100.0;
    vec![
        member.index.to_string(),
        member.label.to_string(),
        format!("{:.0}", motor.max_speed_deg_per_s),
        format!("{:.1}", motor.dead_zone_deg),
        format!("{:.1}", motor.lag_ms),
        if load_percent.abs() < 0.5 {
            "0".to_string()
        } else {
            format!("{load_percent:+.0}")
        },
        if motor.encoder_noise_counts > 0.0 {
            format!("{:.2}", motor.encoder_noise_counts)
        } else {
            "0".to_string()
        },
        if motor.thermal_drift { "on" } else { "off" }.to_string(),
    ]
}

/// Letters of the targets `outcome` missed: e final error, o overshoot,
/// s settle, r sine RMS.
fn missed(outcome: &Outcome) -> String {
    let met = outcome.met;
    [
        (met.final_error, "e"),
        (met.overshoot, "o"),
        (met.settle, "s"),
        (met.sine, "r"),
    ]
    .iter()
    .filter(|(ok, _)| !ok)
    .map(|(_, letter)| *letter)
    .collect::<Vec<_>>()
    .join(" ")
}

/// The three controllers of a motor, in column order.
fn outcomes(report: &FamilyReport) -> impl Iterator<Item = (&Member, [&Outcome; 3])> {
    report
        .members
        .iter()
        .map(|r| (&r.member, [&r.default, &r.pid, &r.paper]))
}

/// Each controller's name over how many motors met `what` (`count` of its
/// tally).
fn column_headers(report: &FamilyReport, what: &str, count: fn(&Tally) -> usize) -> Vec<String> {
    let summary = &report.summary;
    [
        ("default", &summary.default),
        ("PID tuned on nominal", &summary.pid),
        ("paper as printed", &summary.paper),
    ]
    .iter()
    .map(|(name, tally)| format!("{name}\n{what}: {} of {}", count(tally), summary.motors))
    .collect()
}

fn rows(report: &FamilyReport, cell: impl Fn(&Outcome) -> Cell) -> Vec<HeatRow> {
    outcomes(report)
        .enumerate()
        .map(|(index, (member, outcomes))| HeatRow {
            labels: row_labels(member),
            cells: outcomes.iter().map(|o| cell(o)).collect(),
            starts_group: index > 0 && index == named_members(report),
        })
        .collect()
}

fn label_columns() -> Vec<LabelColumn> {
    LABEL_COLUMNS
        .iter()
        .map(|&(header, right_aligned)| LabelColumn {
            header: header.to_string(),
            right_aligned,
        })
        .collect()
}

/// The nominal motor and the extremes come first; the drawn ones follow.
fn named_members(report: &FamilyReport) -> usize {
    report.members.len().saturating_sub(RANDOM_MEMBERS)
}

fn group_note(report: &FamilyReport) -> String {
    let named = named_members(report);
    format!(
        "Motors 0–{}: the nominal one, the extremes of each range and a USR60-class motor; {}–{}: drawn with seed {}. Noise: encoder noise, counts.",
        named.saturating_sub(1),
        named,
        report.members.len().saturating_sub(1),
        report.seed
    )
}

/// The worst settle time of the ±980-count steps over the motor's bound,
/// each cell outlined where any target is missed.
pub fn settle_map(report: &FamilyReport) -> HeatMap {
    let log = |ratio: f64| ratio.max(1e-9).log2();
    let ticks = [1.0, 1.1, 1.2, 1.3, 1.5, 2.0, 3.0]
        .iter()
        .map(|&r| (log(r), format!("{r}")))
        .chain([(log(RATIO_TOP), format!("{RATIO_TOP}+"))])
        .collect();
    HeatMap {
        title: format!(
            "{} motors, 980-count steps: settle time / the motor's bound (the worse of ±980)",
            report.summary.motors
        ),
        label_columns: label_columns(),
        column_headers: column_headers(report, "all targets", |t| t.all),
        rows: rows(report, |outcome| Cell {
            value: outcome.settle_ratio_980.map(log),
            text: outcome
                .settle_ratio_980
                .map_or("never".to_string(), |r| format!("{r:.2}")),
            tag: missed(outcome),
            marked: !outcome.met.all(),
        }),
        scale: Scale {
            label: "settle / bound".to_string(),
            stops: vec![
                (log(1.0), GOOD),
                (log(SETTLE_RATIO_TARGET), GOOD_EDGE),
                (log(SETTLE_RATIO_TARGET), BAD_EDGE),
                (log(2.0), BAD),
                (log(RATIO_TOP), WORST),
            ],
            ticks,
            missing: Some((NEVER, "never settled".to_string())),
        },
        marked: "misses a target".to_string(),
        notes: vec![
            format!(
                "Bound: the travel at the motor's top speed that way (less or more a load) plus its lag. Target: ≤ {SETTLE_RATIO_TARGET} both ways."
            ),
            format!(
                "Letters: the targets a cell misses. e final error > 0 counts, o overshoot > 0 counts, s settle > {SETTLE_RATIO_TARGET}× the bound, r sine RMS > {SINE_RMS_TARGET_COUNTS} counts;"
            ),
            "on a noisy encoder e is > 1 count and o > 2. Each motor: steps of ±20, ±980, ±10 000 counts, a profiled move to 36°, a 10° 1 Hz sine.".to_string(),
            group_note(report),
        ],
    }
}

/// The worst overshoot of the steps and the profiled move, counts, each
/// cell outlined where the overshoot target is missed.
pub fn overshoot_map(report: &FamilyReport) -> HeatMap {
    let log = |counts: f64| (1.0 + counts.max(0.0)).log2();
    let ticks = [0.0, 1.0, 2.0, 5.0, 10.0, 20.0]
        .iter()
        .map(|&c| (log(c), format!("{c}")))
        .chain([(
            log(OVERSHOOT_TOP_COUNTS),
            format!("{OVERSHOOT_TOP_COUNTS}+"),
        )])
        .collect();
    HeatMap {
        title: format!(
            "{} motors: the worst overshoot of the steps and the profiled move (counts)",
            report.summary.motors
        ),
        label_columns: label_columns(),
        column_headers: column_headers(report, "overshoot", |t| t.overshoot),
        rows: rows(report, |outcome| {
            let counts = outcome.worst_overshoot_counts();
            Cell {
                value: Some(log(counts as f64)),
                text: counts.to_string(),
                tag: String::new(),
                marked: !outcome.met.overshoot,
            }
        }),
        scale: Scale {
            label: "overshoot (counts)".to_string(),
            // Green for none; any overshoot is warm (the outline says where
            // a noisy encoder's allowance covers it).
            stops: vec![
                (log(0.0), GOOD),
                (log(1.0), BAD_EDGE),
                (log(10.0), BAD),
                (log(OVERSHOOT_TOP_COUNTS), WORST),
            ],
            ticks,
            missing: None,
        },
        marked: "misses the overshoot target".to_string(),
        notes: vec![
            "Target: no overshoot (≤ 2 counts on a noisy encoder); 1 count = 0.036°.".to_string(),
            group_note(report),
        ],
    }
}
