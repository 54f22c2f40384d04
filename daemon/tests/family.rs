//! The family of motors that `usmd reproduce family` runs: drawn the same
//! way every time, spanning the ranges it claims, and run deterministically.

use usm_control::motor::MotorParams;
use usm_control::{ControllerConfig, SelfTuningController};
use usmd::reproduce::family::{self, FAMILY_SEED, members};
use usmd::reproduce::family_figures;
use usmd::reproduce::table2::ReproduceError;

#[test]
fn the_family_spans_its_ranges_and_is_drawn_the_same_every_time() {
    let family = members(FAMILY_SEED);
    assert!(family.len() >= 30, "{} members", family.len());
    let again = members(FAMILY_SEED);
    for (one, other) in family.iter().zip(&again) {
        assert_eq!(one.motor, other.motor);
        assert!(one.motor.validate().is_ok(), "{one:?}");
    }
    assert_ne!(members(FAMILY_SEED + 1)[20].motor, family[20].motor);
    let range = |value: fn(&MotorParams) -> f64| {
        family
            .iter()
            .map(|m| value(&m.motor))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(low, high), v| {
                (low.min(v), high.max(v))
            })
    };
    assert_eq!(range(|m| m.max_speed_deg_per_s), (100.0, 300.0));
    assert_eq!(range(|m| m.dead_zone_deg), (1.0, 10.0));
    assert_eq!(range(|m| m.lag_ms), (1.0, 8.0));
    assert_eq!(range(|m| m.load_fraction), (-0.3, 0.3));
    assert_eq!(range(|m| m.encoder_noise_counts), (0.0, 0.5));
    assert!(family.iter().any(|m| m.motor.thermal_drift));
    assert!(family.iter().any(|m| !m.motor.thermal_drift));
    assert!(family.iter().any(|m| m.label == "USR60-class"));
    // Each member has its own noise seed.
    assert_eq!(family[5].motor.seed, 6);
}

#[test]
fn the_family_runs_deterministically() {
    let base = ControllerConfig::default();
    let first = family::reproduce(&base, FAMILY_SEED, family::MID_COUNT).unwrap();
    let one = serde_json::to_string(&first).unwrap();
    let two =
        serde_json::to_string(&family::reproduce(&base, FAMILY_SEED, family::MID_COUNT).unwrap())
            .unwrap();
    assert_eq!(one, two);
    let report: serde_json::Value = serde_json::from_str(&one).unwrap();
    let members = report["members"].as_array().unwrap();
    assert_eq!(report["summary"]["motors"], members.len());
    // Every motor has six steps, a move and a sine for each controller.
    for member in members {
        for controller in ["default", "pid", "paper"] {
            assert_eq!(member[controller]["steps"].as_array().unwrap().len(), 6);
            assert!(member[controller]["profiled"].is_object());
        }
    }
    // The nominal motor under the default configuration ends every step on
    // target, as the paper's reproduction shows it.
    let nominal = &members[0]["default"];
    for step in nominal["steps"].as_array().unwrap() {
        assert_eq!(step["final_error_counts"], 0, "{step}");
    }
    // The heat map: a row per motor, a cell per controller, outlined
    // exactly where a target is missed.
    let map = family_figures::settle_map(&first);
    assert_eq!(map.rows.len(), first.members.len());
    for (row, result) in map.rows.iter().zip(&first.members) {
        assert_eq!(row.labels, family_figures::row_labels(&result.member));
        let outcomes = [&result.default, &result.pid, &result.paper];
        for (cell, outcome) in row.cells.iter().zip(outcomes) {
            assert_eq!(cell.marked, !outcome.met.all(), "{}", result.member.index);
            assert_eq!(cell.value.is_none(), outcome.settle_ratio_980.is_none());
        }
    }
    // And against the summary's own count, worked out apart from the map.
    let summary = &first.summary;
    // Every motor ends every step and the move on target (within a count on
    // the 11 noisy encoders): the dead-zone learner sees a stall through
    // the flicker of a noisy reading (32 of 33 before it did).
    assert_eq!(summary.default.final_error, summary.motors, "{summary:?}");
    for (column, tally) in [&summary.default, &summary.pid, &summary.paper]
        .into_iter()
        .enumerate()
    {
        let marked = map.rows.iter().filter(|r| r.cells[column].marked).count();
        assert_eq!(marked, summary.motors - tally.all, "column {column}");
    }
    // The overshoots apart by load: every step and move counted once, on
    // the side its motor's load sign and direction give, and no more
    // missed than the motors missing the overshoot target could have.
    let aided_moves: usize = first
        .members
        .iter()
        .map(|result| {
            let load = result.member.motor.load_fraction;
            let travels = family::STEPS_COUNTS
                .iter()
                .flat_map(|&size| [size, -size])
                .chain([family::MOVE_TO_COUNTS]);
            travels
                .filter(|&travel| load * (travel as f64) < 0.0)
                .count()
        })
        .sum();
    assert!(aided_moves > 0);
    for (tally, outcomes) in [
        (
            &summary.default,
            first.members.iter().map(|r| &r.default).collect::<Vec<_>>(),
        ),
        (&summary.pid, first.members.iter().map(|r| &r.pid).collect()),
        (
            &summary.paper,
            first.members.iter().map(|r| &r.paper).collect(),
        ),
    ] {
        let by_load = tally.overshoot_by_load;
        assert_eq!(by_load.aided.moves, aided_moves, "{by_load:?}");
        assert_eq!(
            by_load.aided.moves + by_load.others.moves,
            summary.motors * 7
        );
        let missed = by_load.aided.missed + by_load.others.missed;
        let missing_motors = summary.motors - tally.overshoot;
        assert!(
            missed >= missing_motors && missed <= 7 * missing_motors,
            "{by_load:?}"
        );
        let moves_over: usize = outcomes
            .iter()
            .zip(&first.members)
            .map(|(outcome, result)| {
                let (_, allowed) = result.member.allowed_counts();
                let steps = outcome.steps.iter().map(|s| s.overshoot_counts);
                steps
                    .chain([outcome.profiled.overshoot_counts])
                    .filter(|&counts| counts > allowed)
                    .count()
            })
            .sum();
        assert_eq!(missed, moves_over, "{by_load:?}");
    }
    // A load helps the moves against its sign only.
    let (opposing, none) = (&first.members[4].member, &first.members[0].member);
    assert!(opposing.motor.load_fraction > 0.0);
    assert!(opposing.load_aids(-980) && !opposing.load_aids(980));
    assert!(!none.load_aids(980) && !none.load_aids(-980));
}

/// Where the default configuration stands on the extremes it now holds:
/// braking keeps the longest lag's rotor from running past the target (13
/// counts before it; the count it still overshot by went with the speed
/// the brake takes from the counts moved since rest), and dead-zone
/// learning ends the loaded steps on
/// target (6 counts short before it).
#[test]
fn the_default_brakes_ahead_of_the_longest_lag_and_ends_loaded_steps_on_target() {
    let family = members(FAMILY_SEED);
    let default = || -> Result<SelfTuningController, ReproduceError> {
        Ok(SelfTuningController::new(ControllerConfig::default())?)
    };
    let longest_lag = family::outcome(&family[3], default).unwrap();
    assert_eq!(family[3].label, "longest lag");
    assert_eq!(longest_lag.worst_overshoot_counts(), 0, "{longest_lag:?}");
    assert_eq!(longest_lag.worst_error_counts(), 0, "{longest_lag:?}");
    assert!(longest_lag.met.settle, "{longest_lag:?}");
    for loaded in [&family[4], &family[5]] {
        assert!(loaded.label.contains("load"), "{}", loaded.label);
        let outcome = family::outcome(loaded, default).unwrap();
        assert_eq!(
            outcome.worst_error_counts(),
            0,
            "{}: {outcome:?}",
            loaded.label
        );
    }
    // Without braking the longest lag overshoots as before.
    let unbraked = || -> Result<SelfTuningController, ReproduceError> {
        Ok(SelfTuningController::new(ControllerConfig {
            braking: false,
            ..ControllerConfig::default()
        })?)
    };
    let before = family::outcome(&family[3], unbraked).unwrap();
    assert!(before.worst_overshoot_counts() >= 10, "{before:?}");
}

/// The extremes on which the default configuration meets every target of
/// issue 15 from a mid-count start: the nominal motor, the fastest, the
/// slowest with the widest dead-zone, the longest lag, the ±30 % loads,
/// 0.5 counts of encoder noise, thermal drift and the USR60-class motor.
/// The longest lag does only since the brake takes a rotor's speed from
/// the counts moved since rest (it overshot ±20-count steps by a count).
/// From other places inside the count it does not hold: from 0.1 of a
/// count both loads pass a step by a count (`usmd reproduce family
/// --every-start`, docs/reproduction.md §5).
#[test]
fn the_default_meets_every_target_on_nine_extremes() {
    let family = members(FAMILY_SEED);
    let default = || -> Result<SelfTuningController, ReproduceError> {
        Ok(SelfTuningController::new(ControllerConfig::default())?)
    };
    for member in &family[..9] {
        let outcome = family::outcome(member, default).unwrap();
        assert!(outcome.met.all(), "{}: {:?}", member.label, outcome.met);
    }
}
