//! The planner driving simulated motors: where it ends, what it hands
//! to the law, that a snapshot continues it, and that working ahead
//! changes nothing it drives.
use super::*;
use crate::drive::DriveCommand;
use crate::motor::{MotorParams, SimulatedMotor};

const PERIOD_S: f64 = 1.024e-3;

/// A planner that knows nothing of the motor yet, on a 90° limit.
fn facts(ticks_at_rest: u32) -> MotorFacts {
    MotorFacts {
        lag_ticks: 8.0,
        full_speed: [0.0; 2],
        phase_limit_deg: 90.0,
        ticks_at_rest,
    }
}

/// The calibrated motor first, then a fast one with a short lag, a slow
/// one with a wide dead-zone, a long lag, and loads against and with it.
fn unlike_motors() -> [MotorParams; 6] {
    let nominal = MotorParams::default();
    [
        nominal,
        MotorParams {
            max_speed_deg_per_s: 300.0,
            dead_zone_deg: 1.0,
            lag_ms: 1.0,
            ..nominal
        },
        MotorParams {
            max_speed_deg_per_s: 100.0,
            dead_zone_deg: 10.0,
            ..nominal
        },
        MotorParams {
            lag_ms: 8.0,
            ..nominal
        },
        MotorParams {
            load_fraction: 0.3,
            ..nominal
        },
        MotorParams {
            load_fraction: -0.3,
            ..nominal
        },
    ]
}

/// Ticks the reading has stood still, counted as the controller does.
struct Standing {
    last: f64,
    ticks: u32,
}

impl Standing {
    fn from(reading: f64) -> Standing {
        Standing {
            last: reading,
            ticks: 1,
        }
    }

    fn read(&mut self, reading: f64) -> u32 {
        self.ticks = if reading == self.last {
            self.ticks + 1
        } else {
            0
        };
        self.last = reading;
        self.ticks
    }
}

/// One tick of `motor` under `phase_deg`.
fn drive(motor: &mut SimulatedMotor, phase_deg: f64) {
    let drive = DriveCommand {
        enabled: true,
        phase_deg,
    };
    motor.advance(PERIOD_S, drive);
}

/// Drives `motor` from rest `travel_counts` away for a second with the
/// planner alone (the law's ticks counted, not driven): the readings,
/// and the ticks the law would have had off the target (on it, at
/// rest, holding is the law's).
fn short_move(params: MotorParams, travel_counts: f64) -> (Vec<f64>, usize) {
    let mut motor = SimulatedMotor::new(params).unwrap();
    let mut planner = ShortMove::default();
    let start = motor.encoder_counts() as f64;
    let (mut readings, mut law_ticks, mut ticks_at_rest) = (vec![start], 0, 1);
    for _ in 0..1000 {
        let reading = motor.encoder_counts() as f64;
        if reading != *readings.last().unwrap() {
            ticks_at_rest = 0;
        } else {
            ticks_at_rest += 1;
        }
        readings.push(reading);
        let phase_deg = planner
            .next_phase_deg(reading, start + travel_counts, true, &facts(ticks_at_rest))
            .unwrap_or_else(|| {
                law_ticks += usize::from(reading != start + travel_counts);
                0.0
            });
        drive(&mut motor, phase_deg);
    }
    (readings, law_ticks)
}

#[test]
fn a_short_move_ends_in_the_target_count_without_passing_it() {
    for params in unlike_motors() {
        // Where a load helps by 30 %, the speed jumps at the dead-zone
        // to 1.4 counts a tick: the last count cannot be planned.
        let travels: &[f64] = if params.load_fraction == 0.0 {
            &[20.0, -20.0, 3.0, -1.0, 40.0]
        } else {
            &[20.0, -20.0, 40.0, -40.0]
        };
        for &travel in travels {
            let (readings, law_ticks) = short_move(params, travel);
            let target = readings[0] + travel;
            let passed = readings
                .iter()
                .any(|&reading| (reading - target) * travel.signum() > 0.0);
            assert_eq!(law_ticks, 0, "{params:?} {travel}");
            assert!(!passed, "{params:?} {travel}: {readings:?}");
            assert_eq!(readings.last(), Some(&target), "{params:?} {travel}");
        }
    }
}

/// Two planners side by side on one motor, one working through its
/// grid ahead of need, the other all on the tick that needs it, driven
/// alike tick by tick: the most grid words any tick of the first went
/// through, and how many of its ticks went past their slice.
fn ahead_and_not(params: MotorParams, travel_counts: f64) -> (usize, usize) {
    let mut motor = SimulatedMotor::new(params).unwrap();
    let mut ahead = ShortMove::default();
    let mut at_need = ShortMove::working_ahead(0);
    let start = motor.encoder_counts() as f64;
    let mut standing = Standing::from(start);
    let (mut most_words, mut past_slice) = (0, 0);
    for tick in 0..1000 {
        let reading = motor.encoder_counts() as f64;
        let facts = facts(standing.read(reading));
        let target = start + travel_counts;
        let phase = ahead.next_phase_deg(reading, target, true, &facts);
        let again = at_need.next_phase_deg(reading, target, true, &facts);
        assert_eq!(phase, again, "{params:?} {travel_counts}: tick {tick}");
        // All but the wait, which one may know before the other.
        let unwaited = |planner: &ShortMove| ShortMoveState {
            wait_ticks: 0,
            ..planner.save()
        };
        assert_eq!(unwaited(&ahead), unwaited(&at_need), "tick {tick}");
        most_words = most_words.max(ahead.worked_words());
        past_slice += usize::from(ahead.worked_words() > WORDS_PER_TICK);
        drive(&mut motor, phase.unwrap_or(0.0));
    }
    (most_words, past_slice)
}

#[test]
fn working_ahead_drives_as_working_at_need_a_slice_a_tick() {
    let nominal = MotorParams::default();
    // A flickering reading restarts the work, and hands the move to the
    // law.
    let noisy = MotorParams {
        encoder_noise_counts: 0.3,
        ..nominal
    };
    for params in unlike_motors().into_iter().chain([noisy]) {
        for travel in [20.0, -20.0, 3.0, -1.0, 40.0] {
            let (most_words, past_slice) = ahead_and_not(params, travel);
            // On the calibrated motor every wait is long enough for the
            // work; a short one (a fast motor's, or a reading that
            // flickers and restarts it) leaves the rest to the tick
            // that needs it.
            if params == nominal {
                assert!(most_words <= WORDS_PER_TICK, "{travel}: {most_words}");
                assert_eq!(past_slice, 0);
            }
        }
    }
}

#[test]
fn a_reading_that_goes_back_a_long_move_or_the_drive_off_is_the_laws() {
    let mut planner = ShortMove::default();
    // At rest long enough, 20 counts to go: the first burst.
    assert_eq!(
        planner.next_phase_deg(0.0, 20.0, true, &facts(50)),
        Some(90.0)
    );
    // Off for the rest after it; a reading back behind the start is noise.
    assert_eq!(
        planner.next_phase_deg(3.0, 20.0, true, &facts(0)),
        Some(0.0)
    );
    assert_eq!(planner.next_phase_deg(-1.0, 20.0, true, &facts(0)), None);
    assert_eq!(planner.next_phase_deg(-1.0, 20.0, true, &facts(1)), None);
    // A new target further than the reach, or a moving reference.
    assert_eq!(planner.next_phase_deg(0.0, 41.0, true, &facts(50)), None);
    assert_eq!(planner.next_phase_deg(0.0, 20.0, false, &facts(50)), None);
    // The drive off in the middle: the target is judged afresh, a
    // rotor still moving then is the law's, one at rest planned anew.
    let mut planner = ShortMove::default();
    assert_eq!(
        planner.next_phase_deg(0.0, 20.0, true, &facts(50)),
        Some(90.0)
    );
    planner.interrupt();
    assert_eq!(planner.next_phase_deg(2.0, 20.0, true, &facts(0)), None);
    planner.interrupt();
    assert_eq!(
        planner.next_phase_deg(3.0, 20.0, true, &facts(50)),
        Some(90.0)
    );
    // A reading that changes before the first burst.
    let mut planner = ShortMove::default();
    assert_eq!(
        planner.next_phase_deg(0.0, 20.0, true, &facts(1)),
        Some(0.0)
    );
    assert_eq!(planner.next_phase_deg(1.0, 20.0, true, &facts(0)), None);
}

#[test]
fn a_state_from_a_file_that_cannot_be_is_dropped() {
    let mut planner = ShortMove::default();
    planner.next_phase_deg(0.0, 20.0, true, &facts(50));
    let planned = planner.save();
    for bad in [
        ShortMoveState {
            burst_sin: 2.0,
            ..planned
        },
        ShortMoveState {
            position_high: f64::NAN,
            ..planned
        },
        ShortMoveState {
            direction: 0.5,
            ..planned
        },
        ShortMoveState {
            measured_speed: 4.0,
            speed_span: 1.5,
            ..planned
        },
    ] {
        let mut loaded = ShortMove::default();
        loaded.load(&bad);
        assert_eq!(loaded.save(), ShortMoveState::default(), "{bad:?}");
    }
    let mut loaded = ShortMove::default();
    loaded.load(&planned);
    assert_eq!(loaded.save(), planned);
}

#[test]
fn a_loaded_planner_continues_exactly() {
    let params = MotorParams {
        load_fraction: -0.2,
        ..MotorParams::default()
    };
    let mut motor = SimulatedMotor::new(params).unwrap();
    let mut planner = ShortMove::default();
    let mut copy = None::<ShortMove>;
    let mut standing = Standing::from(motor.encoder_counts() as f64);
    for tick in 0..400 {
        let reading = motor.encoder_counts() as f64;
        let ticks_at_rest = standing.read(reading);
        let phase = planner.next_phase_deg(reading, 25.0, true, &facts(ticks_at_rest));
        if let Some(copied) = &mut copy {
            let again = copied.next_phase_deg(reading, 25.0, true, &facts(ticks_at_rest));
            assert_eq!(again, phase, "tick {tick}");
        }
        if tick == 120 {
            // Mid-move, with motors struck out.
            assert!(planner.save().feasible != FULL_GRID);
            let mut loaded = ShortMove::default();
            loaded.load(&planner.save());
            copy = Some(loaded);
        }
        drive(&mut motor, phase.unwrap_or(0.0));
    }
    assert_eq!(copy.map(|copied| copied.save()), Some(planner.save()));
}
