//! The family judged from several places inside the count its rotors
//! start in. The encoder does not show where a resting rotor lies inside
//! its count, and where a move ends depends on it: here a motor meets the
//! targets only if it meets them from every one of [`START_FRACTIONS`].

use serde::Serialize;
use usm_control::ControllerConfig;
use usm_control::motor::MotorParams;

use super::family::{self, FamilyReport, MemberResult, Outcome, OvershootByLoad, Summary, Tally};
use super::pid_tuning::tune_on_cold_motor;
use super::table2::ReproduceError;

/// Where the rotors start inside their first count, fractions of a count.
pub const START_FRACTIONS: [f64; 5] = [0.1, 0.3, 0.5, 0.7, 0.9];

#[derive(Debug, Clone, Serialize)]
pub struct StartsReport {
    pub seed: u64,
    pub start_fractions_of_count: Vec<f64>,
    pub motors: usize,
    pub default: StartsTally,
    pub pid: StartsTally,
    pub paper: StartsTally,
}

/// One controller over the starts.
#[derive(Debug, Clone, Serialize)]
pub struct StartsTally {
    /// Motors meeting every target from each start, in the order of
    /// `start_fractions_of_count`.
    pub all_by_start: Vec<usize>,
    /// Motors meeting every target from every start.
    pub all_from_every_start: usize,
    /// The motors (their indices) that miss a target from some start.
    pub missing: Vec<usize>,
    /// The moves passing the overshoot target, summed over the starts.
    pub overshoot_by_load: OvershootByLoad,
}

impl StartsTally {
    fn of(
        reports: &[FamilyReport],
        motors: usize,
        outcome: fn(&MemberResult) -> &Outcome,
        tally: fn(&Summary) -> &Tally,
    ) -> StartsTally {
        let met = |report: &FamilyReport, index: usize| outcome(&report.members[index]).met.all();
        let missing: Vec<usize> = (0..motors)
            .filter(|&index| !reports.iter().all(|report| met(report, index)))
            .collect();
        StartsTally {
            all_by_start: reports
                .iter()
                .map(|report| tally(&report.summary).all)
                .collect(),
            all_from_every_start: motors - missing.len(),
            missing,
            overshoot_by_load: reports
                .iter()
                .map(|report| tally(&report.summary).overshoot_by_load)
                .fold(OvershootByLoad::default(), OvershootByLoad::plus),
        }
    }
}

/// The family drawn with `seed` (as [`family::reproduce`] runs it, the
/// PID tuned once), once from each of [`START_FRACTIONS`].
pub fn reproduce(base: &ControllerConfig, seed: u64) -> Result<StartsReport, ReproduceError> {
    let pid = tune_on_cold_motor(MotorParams::default())?;
    let reports = START_FRACTIONS
        .iter()
        .map(|&start| family::reproduce_with(base, seed, start, pid))
        .collect::<Result<Vec<_>, _>>()?;
    let motors = reports.first().map_or(0, |report| report.members.len());
    Ok(StartsReport {
        seed,
        start_fractions_of_count: START_FRACTIONS.to_vec(),
        motors,
        default: StartsTally::of(&reports, motors, |r| &r.default, |s| &s.default),
        pid: StartsTally::of(&reports, motors, |r| &r.pid, |s| &s.pid),
        paper: StartsTally::of(&reports, motors, |r| &r.paper, |s| &s.paper),
    })
}
