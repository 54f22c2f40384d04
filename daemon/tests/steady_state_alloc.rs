//! Proof that a steady-state tick allocates nothing: the real loop pieces
//! (simulated backend, controller, lock-free command and state queues,
//! CLOCK_MONOTONIC sleeps) under a global allocator that counts every
//! allocation and free made on the loop's thread while a tick runs. Between
//! ticks the same thread publishes the samples over iceoryx2 to a live
//! subscriber, uncounted, as the daemon's main thread does.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

mod common;

use common::state_reader::StateReader;
use usm_control::ControllerConfig;
use usm_control::motion::MotionLimits;
use usm_control::motion::{StreamPoint, WaveShape, Waveform};
use usm_control::motor::MotorParams;
use usm_shm_schema::HomingMethod;
use usm_shm_schema::{InstanceName, StateSample};
use usmd::homing::HomingPlan;
use usmd::ipc::TelemetryPublisher;
use usmd::loop_body::LoopCommand;
use usmd::motion_config::MotionConfig;
use usmd::offline::scenario::virtual_runner;
use usmd::offline::simulated_loop;
use usmd::points::PointQueue;
use usmd::rt::MonotonicClock;
use usmd::runner::{LoopStatus, Runner, StateQueue, StateSink};

struct CountingAllocator;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    // Per thread, so that the tests, which run in parallel, count only
    // their own loop's ticks.
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn counting() -> bool {
    COUNTING.try_with(Cell::get).unwrap_or(false)
}

fn count_one() {
    let _ = ALLOCATIONS.try_with(|count| count.set(count.get() + 1));
}

/// Allocations and frees counted on this thread so far.
fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if counting() {
            count_one();
        }
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        if counting() {
            count_one();
        }
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if counting() {
            count_one();
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

const PERIOD_NS: u32 = 1_024_000;

fn homing_plan(method: HomingMethod) -> HomingPlan {
    let limits = MotionConfig::default().rules(10_000).default;
    HomingPlan {
        method,
        search: MotionLimits {
            velocity_counts_per_s: 2000.0,
            ..limits
        },
        latch: limits,
        search_range_counts: 11_000.0,
        index_direction: 1.0,
        offset_counts: 0,
    }
}

#[test]
fn a_steady_state_tick_allocates_nothing() {
    let instance = InstanceName::new(&format!("alloc-{}", std::process::id())).unwrap();
    // Dropped last, also when an assertion fails: no files are left behind.
    let _instance_dir =
        usm_shm_schema::instance_dir::InstanceDir::open(&instance).expect("instance directory");
    {
        let mut publisher = TelemetryPublisher::create(&instance).expect("state publisher");
        let reader = StateReader::open(&instance);
        let subscriber = &reader.subscriber;

        let mut body = simulated_loop(
            MotorParams {
                index_at: Some(400),
                ..MotorParams::default()
            },
            ControllerConfig::default(),
            PERIOD_NS,
            true,
        )
        .unwrap();
        let (mut to_points, from_relay) = rtrb::RingBuffer::new(256);
        body.attach_points(PointQueue::new(from_relay));
        let (mut to_loop, from_server) = rtrb::RingBuffer::<LoopCommand>::new(64);
        let (states, mut from_loop) = StateQueue::new(4096);
        let mut runner = Runner::new(
            body,
            MonotonicClock::new(PERIOD_NS.into()),
            from_server,
            states,
        );
        let status = LoopStatus::default();

        let mut received = 0u64;
        let mut counted_ticks = 0u64;
        let mut before_short_move = 0;
        for tick in 0..4100u64 {
            // Commands arrive while the motor moves: steps and profiled
            // moves back and forth, a move replaced mid-way, a stop,
            // waves (with the law's feed-forward) of both shapes, and new
            // gains (`usmctl set`) in the middle of one, and a streamed
            // trajectory that runs dry; then homing: here, and on the
            // index (a search, the latch, the stop and the return), then
            // a move in the new reference, and a step of 20 counts from
            // rest there, which the short-move planner drives in bursts
            // (working through its grid while the drive is off).
            let id = tick + 1;
            let limits = MotionConfig::default().rules(10_000).default;
            let command = match tick {
                0 | 600 => Some(LoopCommand::SetpointAbsolute { id, counts: 1000 }),
                300 => Some(LoopCommand::SetpointAbsolute { id, counts: -200 }),
                900 => Some(LoopCommand::Move {
                    id,
                    target_counts: 2000,
                    limits,
                }),
                1100 => Some(LoopCommand::Move {
                    id,
                    target_counts: 0,
                    limits,
                }),
                1300 => Some(LoopCommand::Stop { id, limits }),
                1500 | 1900 => Some(LoopCommand::Track {
                    id,
                    wave: Waveform {
                        shape: if tick == 1500 {
                            WaveShape::Sine
                        } else {
                            WaveShape::Triangle
                        },
                        center_counts: 0.0,
                        amplitude_counts: 100.0,
                        frequency_hz: 5.0,
                        duration_s: 0.3,
                    },
                    limits,
                }),
                2200 => Some(LoopCommand::Stop { id, limits }),
                2300 => Some(LoopCommand::TrackStream {
                    id,
                    stream_id: 7,
                    first: StreamPoint {
                        time_s: 0.0,
                        position_counts: 0.0,
                        last: false,
                    },
                    limits,
                }),
                2000 => Some(LoopCommand::Tune {
                    id,
                    live: ControllerConfig {
                        kp: 4.0,
                        lambda: 0.5,
                        ..ControllerConfig::default()
                    }
                    .live(),
                    on_target_window_counts: 2.0,
                    on_target_settle_periods: 10,
                }),
                2600 => Some(LoopCommand::Home {
                    id,
                    plan: homing_plan(HomingMethod::Here),
                }),
                2700 => Some(LoopCommand::Home {
                    id,
                    plan: homing_plan(HomingMethod::Index),
                }),
                3700 => Some(LoopCommand::Move {
                    id,
                    target_counts: 100,
                    limits,
                }),
                3900 => Some(LoopCommand::SetpointAbsolute { id, counts: 120 }),
                _ => None,
            };
            if let Some(command) = command {
                to_loop.push(command).unwrap();
            }
            // A streamed trajectory's points, one a tick, until it runs dry.
            if (2300..2350).contains(&tick) {
                let point = StreamPoint {
                    time_s: (tick - 2299) as f64 * 0.002,
                    position_counts: (tick - 2299) as f64,
                    last: false,
                };
                to_points.push((7, point)).unwrap();
            }
            if tick == 3900 {
                before_short_move = runner.body.position_counts();
            }
            let measure = tick >= 100;
            COUNTING.with(|c| c.set(measure));
            runner.step(&status);
            COUNTING.with(|c| c.set(false));
            counted_ticks += u64::from(measure);
            publisher.publish_pending(&mut from_loop);
            while let Ok(Some(_sample)) = subscriber.receive() {
                received += 1;
            }
        }
        assert!(
            received >= 3500,
            "the subscriber saw only {received} samples"
        );
        assert_eq!(
            allocations(),
            0,
            "{counted_ticks} steady-state ticks allocated"
        );
        assert_eq!(publisher.send_failures, 0);
        assert_eq!(runner.sink.dropped(), 0);
        // The timing histograms were filled and handed over on the counted ticks too.
        let stats = publisher.latest_stats.expect("statistics handed over");
        assert!(stats.ticks > 1000, "{}", stats.ticks);
        assert_eq!(stats.wakeup_latency.total(), stats.ticks);
        assert_eq!(runner.stats().ticks, 4100);
        assert_eq!(runner.body.stream_dry_count(), 1, "the stream ran dry");
        let referencing = runner.body.referencing();
        assert!(referencing.referenced(), "homed on the index");
        assert_eq!(referencing.attempts(), 2, "here, then the index");
        assert_eq!(referencing.offset_counts(), -400, "the mark at 400 reads 0");
        // In the homed reference: at rest on 100, then bursts towards 120.
        let homed = |reading: i64| reading + referencing.offset_counts();
        let (before, after) = (
            homed(before_short_move),
            homed(runner.body.position_counts()),
        );
        assert!(
            before == 100 && (110..=120).contains(&after),
            "the short move: {before} -> {after}"
        );
    }
}

/// The readings a run showed after `from_tick`: the lowest and highest,
/// kept without allocating, inside the tick.
struct Readings {
    from_tick: u64,
    lowest: i64,
    highest: i64,
}

impl StateSink for Readings {
    fn publish(&mut self, sample: &StateSample) {
        if sample.tick >= self.from_tick {
            self.lowest = self.lowest.min(sample.position_counts);
            self.highest = self.highest.max(sample.position_counts);
        }
    }
}

/// The same on a noisy encoder, where the controller judges a flickering
/// reading by the course's mean, trend and median (the brake's coast, the
/// dead-zone learner and the on-target test): a step, then the held
/// target with the reading flickering about it, allocates nothing either.
#[test]
fn a_flickering_reading_allocates_nothing() {
    let motor = MotorParams {
        encoder_noise_counts: 0.5,
        ..MotorParams::default()
    };
    let controller = usm_control::SelfTuningController::new(ControllerConfig::default()).unwrap();
    let readings = Readings {
        from_tick: 2000,
        lowest: i64::MAX,
        highest: i64::MIN,
    };
    // After the first ticks, which hold the position the loop found.
    let script = vec![(
        10,
        LoopCommand::SetpointAbsolute {
            id: 1,
            counts: 1000,
        },
    )];
    let mut runner = virtual_runner(motor, controller, PERIOD_NS, script, readings).unwrap();
    let status = LoopStatus::default();
    for tick in 0..3000u64 {
        let measure = tick >= 100;
        COUNTING.with(|c| c.set(measure));
        runner.step(&status);
        COUNTING.with(|c| c.set(false));
    }
    // Held on the target, the reading flickered over a few counts.
    let Readings {
        lowest, highest, ..
    } = runner.sink;
    assert!(lowest < highest, "{lowest}..{highest}");
    assert!(lowest >= 997 && highest <= 1003, "{lowest}..{highest}");
    assert_eq!(allocations(), 0, "flickering ticks allocated");
}
