//! Cost of one controller tick and of one full loop tick (encoder read,
//! estimation, control law, drive write, hand-off of the sample), plus the
//! main thread's iceoryx2 publish of one sample to a live subscriber.
//! Also the offline simulator's throughput in ticks per second.
//! Run with `cargo bench -p usmd --bench tick`.

use std::hint::black_box;

#[path = "../tests/common/state_reader.rs"]
mod state_reader;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use usm_control::motor::MotorParams;
use usm_control::{ControllerConfig, SelfTuningController};
use usm_shm_schema::{InstanceName, StateSample};
use usmd::ipc::TelemetryPublisher;
use usmd::loop_body::LoopCommand;
use usmd::motion_config::MotionConfig;
use usmd::offline::simulated_loop;
use usmd::runner::{LoopStatus, Runner, StateQueue, VirtualClock};

use state_reader::StateReader;

const PERIOD_NS: u32 = 1_024_000;

fn controller_tick(c: &mut Criterion) {
    let mut controller = SelfTuningController::new(ControllerConfig::default()).unwrap();
    let mut position = 0.0;
    c.bench_function(
        "controller_tick (RLS + Diophantine + eq. 3, n=2 m=1 d=1)",
        |b| {
            b.iter(|| {
                let output = controller.next_control_output(black_box(position), black_box(1000.0));
                // A crude plant keeps the regressor changing, as in a move.
                position = (position + output.u0 * 0.1).clamp(-2000.0, 2000.0);
                output
            })
        },
    );
}

/// The same on a held target whose reading flickers a count or two around
/// it: the ticks on which the on-target test sorts the course for its
/// median.
fn controller_tick_flickering(c: &mut Criterion) {
    let mut controller = SelfTuningController::new(ControllerConfig::default()).unwrap();
    let flicker = [
        0.0, 1.0, -1.0, 0.0, 1.0, -2.0, 0.0, -1.0, 0.0, 1.0, 0.0, -1.0,
    ];
    let mut readings = flicker.iter().cycle();
    c.bench_function(
        "controller_tick_flickering (the same, held on target, reading flickering ±2)",
        |b| {
            b.iter(|| {
                let offset = readings.next().copied().unwrap_or(0.0);
                controller.next_control_output(black_box(1000.0 + offset), black_box(1000.0))
            })
        },
    );
}

/// The ticks on which a short move's bursts start: a rotor held still a
/// count from its target gets its first burst on the tick 9 after it
/// stands (planned over the whole grid of candidate motors), the next on
/// tick 30 (the first one's travel read, then planned). Each is timed from
/// a copy of the controller taken just before it. The planner works
/// through its grid while the drive is off before them (16 of its 64
/// words a tick), so these finish what is left.
fn controller_tick_planning(c: &mut Criterion) {
    let mut controller = SelfTuningController::new(ControllerConfig::default()).unwrap();
    // On the target first: then a count out is the last count's, planned.
    controller.next_control_output(1000.0, 1000.0);
    let mut before = Vec::new();
    for tick in 0..31 {
        before.push(controller.clone());
        let phase_deg = controller.next_control_output(999.0, 1000.0).phase_deg;
        assert_eq!(phase_deg != 0.0, tick == 9 || tick == 30, "tick {tick}");
    }
    for (tick, what) in [(9, "first burst"), (30, "next burst")] {
        let start = &before[tick];
        let name = format!("controller_tick_planning ({what}, tick {tick} at rest)");
        c.bench_function(&name, |b| {
            b.iter_batched(
                || start.clone(),
                |mut controller| controller.next_control_output(black_box(999.0), 1000.0),
                BatchSize::SmallInput,
            )
        });
    }
}

/// The slowest controller tick of a 20-count step on the calibrated
/// motor, which the short-move planner drives in bursts: each iteration is
/// the whole move (1000 ticks), timed tick by tick, and counts its slowest.
fn controller_tick_slowest_of_short_move(c: &mut Criterion) {
    use usm_control::DriveCommand;
    use usm_control::motor::SimulatedMotor;
    let slowest_tick = || {
        let mut motor = SimulatedMotor::new(MotorParams::default()).unwrap();
        let mut controller = SelfTuningController::new(ControllerConfig::default()).unwrap();
        let mut slowest = std::time::Duration::ZERO;
        for _ in 0..1000 {
            let reading = motor.encoder_counts() as f64;
            let started = std::time::Instant::now();
            let output = controller.next_control_output(black_box(reading), 20.0);
            slowest = slowest.max(started.elapsed());
            let drive = DriveCommand {
                enabled: true,
                phase_deg: output.phase_deg,
            };
            motor.advance(f64::from(PERIOD_NS) * 1e-9, drive);
        }
        slowest
    };
    c.bench_function(
        "controller_tick_slowest (the slowest tick of a 20-count short move)",
        |b| b.iter_custom(|iterations| (0..iterations).map(|_| slowest_tick()).sum()),
    );
}

/// One loop tick on the simulated motor, kept moving by `command`, which
/// sends a new target every `every` ticks.
fn bench_loop(
    c: &mut Criterion,
    name: &str,
    every: u64,
    command: impl Fn(u64, i64) -> LoopCommand,
) {
    let body = simulated_loop(
        MotorParams::default(),
        ControllerConfig::default(),
        PERIOD_NS,
        true,
    )
    .unwrap();
    let (mut to_loop, from_server) = rtrb::RingBuffer::<LoopCommand>::new(64);
    let (states, mut from_loop) = StateQueue::new(4096);
    let mut runner = Runner::new(
        body,
        VirtualClock::new(PERIOD_NS.into()),
        from_server,
        states,
    );
    let status = LoopStatus::default();
    let mut tick = 0u64;
    c.bench_function(name, |b| {
        b.iter(|| {
            if tick.is_multiple_of(every) {
                let counts = if tick.is_multiple_of(2 * every) {
                    1000
                } else {
                    0
                };
                let _ = to_loop.push(command(tick + 1, counts));
            }
            tick += 1;
            runner.step(&status);
            // What the main thread does; negligible next to the tick.
            while from_loop.samples.pop().is_ok() {}
            while from_loop.snapshots.pop().is_ok() {}
        })
    });
}

fn loop_tick(c: &mut Criterion) {
    bench_loop(
        c,
        "loop_tick (read, estimate, control, write, queue sample; sim motor)",
        500,
        |id, counts| LoopCommand::SetpointAbsolute { id, counts },
    );
}

/// The same with a profiled move in progress most of the time (a 36° move
/// at the `[motion]` defaults takes 0.845 s, 825 of every 1000 ticks).
fn loop_tick_profiled(c: &mut Criterion) {
    let limits = MotionConfig::default().rules(10_000).default;
    bench_loop(
        c,
        "loop_tick_profiled (the same, tracking an S-curve move)",
        1000,
        move |id, counts| LoopCommand::Move {
            id,
            target_counts: counts,
            limits,
        },
    );
}

/// The same following a sine that never ends (sin/cos each tick, and the
/// law's feed-forward).
fn loop_tick_wave(c: &mut Criterion) {
    let limits = MotionConfig::default().rules(10_000).default;
    bench_loop(
        c,
        "loop_tick_wave (the same, tracking a 10° sine at 1 Hz)",
        // Commanded at the first tick, never again.
        1 << 40,
        move |id, _| LoopCommand::Track {
            id,
            wave: usm_control::motion::Waveform {
                shape: usm_control::motion::WaveShape::Sine,
                center_counts: 0.0,
                amplitude_counts: 278.0,
                frequency_hz: 1.0,
                duration_s: f64::INFINITY,
            },
            limits,
        },
    );
}

fn iceoryx2_publish(c: &mut Criterion) {
    let instance = InstanceName::new(&format!("bench-{}", std::process::id())).unwrap();
    let _instance_dir = usm_shm_schema::instance_dir::InstanceDir::open(&instance).unwrap();
    let mut publisher = TelemetryPublisher::create(&instance).unwrap();
    let reader = StateReader::open(&instance);
    let sample = StateSample::default();
    let mut sent = 0u64;
    c.bench_function(
        "iceoryx2_publish (main thread, one sample, one subscriber)",
        |b| {
            b.iter(|| {
                publisher.publish(black_box(&sample));
                sent += 1;
                if sent.is_multiple_of(512) {
                    while let Ok(Some(_)) = reader.subscriber.receive() {}
                }
            })
        },
    );
    drop(reader);
    drop(publisher);
}

/// The mmap backend's share of a tick: STATUS, ENCODER_COUNT and (a 1.1
/// block) INDEX_EVENTS, INDEX_COUNT and INPUTS read, PHASE_COMMAND and
/// WATCHDOG_KICK written, on a register file in /dev/shm.
fn mmap_backend_tick(c: &mut Criterion) {
    use usmd::backend::fpga::RegisterMap;
    use usmd::backend::{Backend, DriveCommand, MmapBackend, MmapConfig};
    let path = std::env::temp_dir().join(format!("usm-bench-{}.regs", std::process::id()));
    let _block = RegisterMap::create_file(&path).unwrap();
    let mut backend = MmapBackend::open(&MmapConfig {
        device: path.clone(),
        address: None,
        counts_per_rev: 10_000,
        watchdog_timeout_us: 10_000,
        drive_frequency_hz: 51_500,
    })
    .unwrap();
    let mut phase = 0.0;
    c.bench_function(
        "mmap_backend read + write (7 volatile 32-bit accesses, map 1.1)",
        |b| {
            b.iter(|| {
                let reading = backend.read(1).unwrap();
                phase = (phase + 0.5) % 90.0;
                backend
                    .write(DriveCommand {
                        enabled: true,
                        phase_deg: black_box(phase),
                    })
                    .unwrap();
                reading
            })
        },
    );
    drop(backend);
    let _ = std::fs::remove_file(path);
}

/// What the timing histograms add to a tick: two bucket increments and two maxima.
fn stats_record(c: &mut Criterion) {
    let mut stats = usm_shm_schema::StatsSample::default();
    let mut tick = 0u64;
    c.bench_function("loop statistics: record one tick", |b| {
        b.iter(|| {
            tick += 1;
            // Values spread over many buckets, as real latencies are.
            let wakeup = 20_000 + (tick * 7919) % 100_000;
            stats.record_tick(tick, black_box(wakeup), black_box(900 + tick % 4000));
        })
    });
    black_box(&stats);
}

/// Offline simulation throughput: `usmd simulate`'s whole path (virtual
/// clock, loop body, step metrics) for a 10-second step run.
fn offline_throughput(c: &mut Criterion) {
    const TICKS: u64 = 9766;
    let mut group = c.benchmark_group("offline");
    group.throughput(criterion::Throughput::Elements(TICKS));
    group.bench_function("simulate 10 s step (ticks per second)", |b| {
        b.iter(|| {
            let controller = SelfTuningController::new(ControllerConfig::default()).unwrap();
            usmd::offline::run_step(
                MotorParams::default(),
                controller,
                PERIOD_NS,
                20,
                1000,
                TICKS,
                false,
            )
            .unwrap()
            .metrics
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    // Criterion's own plots would draw text through the workspace's plotters
    // build, which has no system fonts; the numbers are what matter here.
    config = Criterion::default().without_plots();
    targets = controller_tick, controller_tick_flickering, controller_tick_planning, controller_tick_slowest_of_short_move, loop_tick, loop_tick_profiled, loop_tick_wave, iceoryx2_publish, mmap_backend_tick, stats_record, offline_throughput
}
criterion_main!(benches);
