//! The family judged from several places inside the count its rotors
//! start in. The encoder does not show where a resting rotor lies inside
//! its count, and where a move ends depends on it: here a motor meets the
//! targets only if it meets them from every one of [`START_FRACTIONS`].

use serde::Serialize;
use usm_control::ControllerConfig;

use super::family::{self, FamilyReport, MemberResult, Outcome};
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
}

impl StartsTally {
    fn of(reports: &[FamilyReport], outcome: fn(&MemberResult) -> &Outcome) -> StartsTally {
        let met = |report: &FamilyReport, index: usize| outcome(&report.members[index]).met.all();
        let motors = reports.first().map_or(0, |report| report.members.len());
        let missing: Vec<usize> = (0..motors)
            .filter(|&index| !reports.iter().all(|report| met(report, index)))
            .collect();
        StartsTally {
            all_by_start: reports
                .iter()
                .map(|report| (0..motors).filter(|&index| met(report, index)).count())
                .collect(),
            all_from_every_start: motors - missing.len(),
            missing,
        }
    }
}

/// The family drawn with `seed` (as [`family::reproduce`] runs it), once
/// from each of [`START_FRACTIONS`].
pub fn reproduce(base: &ControllerConfig, seed: u64) -> Result<StartsReport, ReproduceError> {
    let reports = START_FRACTIONS
        .iter()
        .map(|&start| family::reproduce(base, seed, start))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(StartsReport {
        seed,
        start_fractions_of_count: START_FRACTIONS.to_vec(),
        motors: reports.first().map_or(0, |report| report.members.len()),
        default: StartsTally::of(&reports, |result| &result.default),
        pid: StartsTally::of(&reports, |result| &result.pid),
        paper: StartsTally::of(&reports, |result| &result.paper),
    })
}
