//! Start-up, the command-serving main thread, and shutdown of the daemon.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use usm_shm_schema::instance_dir::InstanceDir;
use usm_shm_schema::{InfoSample, InstanceName, LatencyHistogram, StatsSample};
use usmd::backend::fpga::{GpiocdevLines, LineFlags, spawn_line_supervisor};
use usmd::backend::{Backend, MmapBackend, SimBackend};
use usmd::commands::{AxisView, CommandRules, HomingRules};
use usmd::config::{BackendKind, Config};
use usmd::ipc::{CommandServer, DeadNodeSweep, LoopView, TelemetryPublisher};
use usmd::loop_body::{LoopBody, LoopCommand};
use usmd::rt::{CpuLatencyGuard, LoopThread, spawn_loop_thread};
use usmd::runner::{LoopStatus, StateQueue, StateQueueReceiver};

use crate::cli::{BackendArg, RunArgs};
use crate::selfcheck::{log_rt_report, run_self_check};
use crate::supervision::Supervision;

/// Commands waiting for the loop; more than a few means the loop is not ticking.
const POINT_QUEUE: usize = 2048;
const COMMAND_QUEUE: usize = 64;

/// Samples waiting to be published: 4 s of ticks, so a main thread starved
/// for seconds on a loaded machine still loses nothing.
const STATE_QUEUE: usize = 4096;

/// How often the main thread removes what dead clients left on the instance.
const DEAD_NODE_SWEEP_INTERVAL: Duration = Duration::from_secs(2);
/// A pass this long after the one before follows a stall of the main thread.
const STALLED_PASS: Duration = Duration::from_secs(1);

/// Read when no --config is given and the file exists.
pub const DEFAULT_CONFIG: &str = "/etc/usmd/usmd.toml";

/// How often the main thread publishes queued samples and looks for requests.
const SERVE_INTERVAL: Duration = Duration::from_micros(500);

pub fn run(cli: RunArgs) -> Result<()> {
    let instance = InstanceName::new(&cli.instance)?;
    // Before anything that could take long: a bad NOTIFY_SOCKET is a set-up error.
    let supervision = Supervision::from_env()?;
    let (config, config_source) = effective_config(&cli)?;
    let rt = config.rt_options();
    rt.validate()?;

    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, Arc::clone(&stop))
            .context("cannot install signal handlers")?;
    }

    // validate() bounds the period to 100 ms, far inside u32 nanoseconds.
    let period_ns = config.loop_.period_ns as u32;
    match config.backend {
        BackendKind::Sim => {
            // Dropped last, after every node: the instance leaves no files behind.
            let (_instance_dir, start_enabled) = survey_instance(&instance, &config)?;
            let backend = SimBackend::from_params(config.motor, period_ns)?;
            let body = LoopBody::from_config(backend, &config, start_enabled)?;
            serve(
                &instance,
                (&config, &config_source),
                body,
                None,
                &stop,
                supervision,
            )
        }
        BackendKind::Mmap => {
            let mmap = config.mmap_config()?;
            // The device first: its refusal is what a user without access
            // to it needs to hear.
            let backend = MmapBackend::open(&mmap)?;
            // Dropped last, after every node: the instance leaves no files behind.
            let (_instance_dir, start_enabled) = survey_instance(&instance, &config)?;
            let (backend, lines) = start_safety_lines(backend, &config)?;
            tracing::info!(
                "FPGA block at {} checked (ID USM1, version 1.{}{})",
                backend.device().display(),
                backend.version_minor(),
                if backend.has_reference_inputs() {
                    ""
                } else {
                    ": no index latch or switch inputs in the block"
                }
            );
            let body = LoopBody::from_config(backend, &config, start_enabled)?;
            serve(
                &instance,
                (&config, &config_source),
                body,
                lines,
                &stop,
                supervision,
            )
        }
    }
}

type LineSupervisor = (
    std::thread::JoinHandle<Option<usmd::backend::fpga::GpioError>>,
    Arc<AtomicBool>,
);

/// The GPIO safety and switch lines, if configured: the backend learns of a
/// fault and of the switch levels through flags a thread of their own keeps,
/// and drives the enable line through another.
fn start_safety_lines(
    backend: MmapBackend,
    config: &Config,
) -> Result<(MmapBackend, Option<LineSupervisor>)> {
    let Some(specs) = config.safety_lines()? else {
        return Ok((backend, None));
    };
    let requested = GpiocdevLines::request(&specs)?;
    let flags = LineFlags::default();
    let mut backend =
        backend.with_safety_lines(Arc::clone(&flags.fault), Arc::clone(&flags.drive_wanted));
    if specs.has_switches() {
        backend = backend.with_gpio_switches(Arc::clone(&flags.switches));
    }
    let lines_stop = Arc::clone(&flags.stop);
    let handle = spawn_line_supervisor(Box::new(requested), flags)?;
    Ok((backend, Some((handle, lines_stop))))
}

/// Everything after the backend is chosen: the start-up, serving commands
/// until a signal or a failure, and the orderly stop.
fn serve<B: Backend + Send + 'static>(
    instance: &InstanceName,
    (config, config_source): (&Config, &str),
    body: LoopBody<B>,
    lines: Option<LineSupervisor>,
    stop: &AtomicBool,
    supervision: Supervision,
) -> Result<()> {
    let mut daemon = Running::start(instance, (config, config_source), body, lines, supervision)?;
    let failure = daemon.serve_until(stop).err();
    daemon.shut_down()?;
    failure.map_or(Ok(()), Err)
}

/// The daemon between start-up and shutdown: what the main thread serves.
struct Running<'a> {
    instance: &'a InstanceName,
    publisher: TelemetryPublisher,
    server: CommandServer,
    status: Arc<LoopStatus>,
    from_loop: StateQueueReceiver,
    loop_thread: LoopThread,
    supervision: Supervision,
    lines: Option<LineSupervisor>,
    last_sweep: Instant,
    /// When the last pass began: a pass long after it follows a stall.
    last_pass: Instant,
    /// Held while the daemon runs: dropping it releases the request.
    _idle_guard: Option<CpuLatencyGuard>,
}

impl<'a> Running<'a> {
    /// The loud start-up, once: telemetry and the command server, the loop
    /// thread and what its real-time setup achieved, the self-check, the
    /// CPU idle-latency request, then READY=1.
    fn start<B: Backend + Send + 'static>(
        instance: &'a InstanceName,
        (config, config_source): (&Config, &str),
        body: LoopBody<B>,
        lines: Option<LineSupervisor>,
        mut supervision: Supervision,
    ) -> Result<Running<'a>> {
        let mut body = body;
        let summary = ready_summary(instance, (config, config_source))?;
        let rt = config.rt_options();
        let counts_per_rev = body.backend().counts_per_rev();

        let mut publisher = TelemetryPublisher::create(instance)?;
        publish_info(&mut publisher, config);
        let status = Arc::new(LoopStatus::default());
        status.mode.store(body.mode().code(), Ordering::Relaxed);
        let (to_loop, from_server) = rtrb::RingBuffer::<LoopCommand>::new(COMMAND_QUEUE);
        let rules = CommandRules::new(counts_per_rev, &config.supervisor, &config.motion)
            .with_homing(HomingRules {
                config: config.homing,
                required: config.homing_required(),
                available: body.backend().has_reference_inputs(),
            });
        // The loop as it starts, until its first sample comes through.
        let loop_view = LoopView {
            mode: body.mode(),
            setpoint_counts: body.position_counts(),
            last_command_id: 0,
            axis: AxisView {
                position_counts: body.position_counts(),
                ..AxisView::default()
            },
        };
        let tuning = usmd::tuning::Tuning::from_config(config);
        // A streamed trajectory's points, two seconds at one a millisecond.
        let (to_points, from_relay) = rtrb::RingBuffer::new(POINT_QUEUE);
        body.attach_points(usmd::points::PointQueue::new(from_relay));
        let server = CommandServer::create(
            instance,
            to_loop,
            loop_view,
            (rules, tuning, config.loop_.period_ns),
            to_points,
        )?;
        let (states, from_loop) = StateQueue::new(STATE_QUEUE);
        let loop_thread = spawn_loop_thread(
            body,
            from_server,
            states,
            Arc::clone(&status),
            rt.clone(),
            config.loop_.period_ns,
        )?;
        log_rt_report(&loop_thread.report, rt.priority);
        run_self_check(&loop_thread.report, rt.priority, &mut publisher);
        let idle_guard = hold_cpu_idle_latency(config.loop_.cpu_dma_latency_us);
        supervision.ready(&status, &summary);
        tracing::info!("usmd ready: {summary}");
        Ok(Running {
            instance,
            publisher,
            server,
            status,
            from_loop,
            loop_thread,
            supervision,
            lines,
            last_sweep: Instant::now(),
            last_pass: Instant::now(),
            _idle_guard: idle_guard,
        })
    }

    /// Serves until a signal sets `stop`, or until serving fails.
    fn serve_until(&mut self, stop: &AtomicBool) -> Result<()> {
        while !stop.load(Ordering::Relaxed) {
            self.serve_once()?;
            std::thread::sleep(SERVE_INTERVAL);
        }
        Ok(())
    }

    /// One pass of the main thread: now and then sweeps dead clients,
    /// publishes what the loop queued, answers requests, watches the loop.
    fn serve_once(&mut self) -> Result<()> {
        // Before answering: a client killed while this thread was held up
        // (stopped, starved) still looks connected to its requests until
        // its node is swept, so after a stall the sweep comes at once.
        let stalled = self.last_pass.elapsed() >= STALLED_PASS;
        self.last_pass = Instant::now();
        if stalled || self.last_sweep.elapsed() >= DEAD_NODE_SWEEP_INTERVAL {
            sweep_dead_nodes(self.instance);
            self.last_sweep = Instant::now();
        }
        self.publisher.publish_pending(&mut self.from_loop);
        // Before serving: the server judges requests on the loop as clients saw it.
        if let Some(sample) = &self.publisher.latest_state {
            self.server.observe_loop(sample);
        }
        self.publisher.command_counts = self.server.counters();
        self.server.serve_pending()?;
        if self.loop_thread.is_finished() {
            anyhow::bail!("the control loop stopped on its own");
        }
        self.supervision.poll(&self.status);
        Ok(())
    }

    /// The orderly stop: STOPPING=1, the loop ends with the drive off, its
    /// last samples go out, dead clients' files are removed, and the run's
    /// numbers are logged.
    fn shut_down(mut self) -> Result<()> {
        self.supervision.stopping();
        self.status.request_stop();
        let ended = self.loop_thread.join()?;
        // The loop's last sample says the drive is off; subscribers get it too.
        self.publisher.publish_pending(&mut self.from_loop);
        let counters = self.server.counters();
        drop(self.server);
        // Clients killed since the last sweep: their files go with the daemon.
        sweep_dead_nodes(self.instance);
        stop_line_supervisor(self.lines);
        let timing = latency_summary(self.publisher.latest_stats.as_ref());
        tracing::info!(
            "usmd stopped: drive off, {} ticks, {} overruns{timing}, {} samples dropped, {} publish failures, commands accepted {} rejected {} superseded {} abandoned {}",
            ended.ticks,
            ended.overruns,
            ended.samples_dropped,
            self.publisher.send_failures,
            counters.accepted,
            counters.rejected,
            counters.superseded,
            counters.abandoned,
        );
        Ok(())
    }
}

/// The ready line: the instance, where the configuration came from, and the
/// controller it sets.
fn ready_summary(
    instance: &InstanceName,
    (config, config_source): (&Config, &str),
) -> Result<String> {
    let controller_config = config.controller;
    Ok(format!(
        "instance '{instance}', config {config_source}, backend {}, period {:.3} ms, n={} m={} d={} kp={} lambda={} rho={} law={}",
        config.backend.name(),
        config.loop_.period_ns as f64 * 1e-6,
        controller_config.n,
        controller_config.m,
        controller_config.d,
        controller_config.kp,
        controller_config.lambda,
        controller_config.forgetting,
        controller_config.law.name(),
    ))
}

/// The version and the configuration, for recordings and `usmctl info`.
fn publish_info(publisher: &mut TelemetryPublisher, config: &Config) {
    match InfoSample::new(
        env!("CARGO_PKG_VERSION"),
        &config.to_json(),
        monotonic_minus_realtime_ns(),
    ) {
        Some(info) => publisher.publish_info(info),
        None => {
            tracing::warn!("configuration too large for the info service; recordings will lack it")
        }
    }
}

/// Keeps the CPUs out of deep idle states if the configuration asks; a
/// refusal is only a warning.
fn hold_cpu_idle_latency(target_us: Option<u32>) -> Option<CpuLatencyGuard> {
    match CpuLatencyGuard::request(target_us?) {
        Ok(guard) => {
            tracing::info!(
                "CPU idle-state wake-up latency held at {} µs",
                guard.target_us
            );
            Some(guard)
        }
        Err(problem) => {
            tracing::warn!("{problem}");
            None
        }
    }
}

fn stop_line_supervisor(lines: Option<LineSupervisor>) {
    if let Some((handle, lines_stop)) = lines {
        lines_stop.store(true, Ordering::Relaxed);
        if let Ok(Some(error)) = handle.join() {
            tracing::warn!("the GPIO safety lines failed: {error}");
        }
    }
}

/// ", wake-up p99 … µs, execution p99 … µs" from the last statistics, if any.
fn latency_summary(stats: Option<&StatsSample>) -> String {
    let p99 =
        |histogram: &LatencyHistogram| histogram.quantile_ns(0.99).unwrap_or(0) as f64 / 1000.0;
    stats
        .map(|stats| {
            format!(
                ", wake-up p99 {:.1} µs, execution p99 {:.1} µs",
                p99(&stats.wakeup_latency),
                p99(&stats.exec_time)
            )
        })
        .unwrap_or_default()
}

/// IPC first, before the loop drives anything: another user's instance and
/// a second daemon on this one are refused, and what dead processes left is
/// removed. Returns the instance's directory, held until every node is
/// gone, and whether to start enabled: after a crash the axis may be
/// anywhere, with nobody watching it, so safe mode, whatever start_enabled
/// says.
fn survey_instance(instance: &InstanceName, config: &Config) -> Result<(InstanceDir, bool)> {
    let instance_dir = InstanceDir::open(instance)?;
    let takeover = usmd::ipc::take_over(&instance_dir)?;
    log_removed(instance, &takeover.swept);
    let start_enabled = match takeover.crashed_daemon() {
        Some(pid) => {
            tracing::warn!(
                "the previous usmd on instance '{instance}' (pid {pid}) died without stopping: starting with the drive off (safe mode); `usmctl enable` when the axis is safe to move"
            );
            false
        }
        None => config.starts_enabled(),
    };
    Ok((instance_dir, start_enabled))
}

/// Removes and names what dead clients left; a failure is only logged (the
/// next sweep, or the next daemon's start, tries again).
fn sweep_dead_nodes(instance: &InstanceName) {
    match usmd::ipc::sweep_dead_nodes(instance) {
        Ok(sweep) => log_removed(instance, &sweep),
        Err(error) => tracing::warn!("{error}"),
    }
}

fn log_removed(instance: &InstanceName, sweep: &DeadNodeSweep) {
    for dead in &sweep.removed {
        tracing::warn!(
            "removed what a dead process left on instance '{instance}': {} (pid {})",
            dead.role,
            dead.pid
        );
    }
    for stuck in &sweep.not_removed {
        tracing::warn!(
            "could not remove what a dead process left on instance '{instance}': {stuck}"
        );
    }
}

/// The configuration to run with, and where it came from.
fn effective_config(cli: &RunArgs) -> Result<(Config, String)> {
    // Said in the ready line, not now: a refused start-up stays one line.
    let (mut config, source) = match &cli.config {
        Some(path) => (Config::load(path)?, path.display().to_string()),
        None if Path::new(DEFAULT_CONFIG).exists() => (
            Config::load(Path::new(DEFAULT_CONFIG))?,
            DEFAULT_CONFIG.to_string(),
        ),
        None => (
            Config::default(),
            format!("built-in defaults (no {DEFAULT_CONFIG})"),
        ),
    };
    if let Some(backend) = cli.backend {
        config.backend = match backend {
            BackendArg::Sim => BackendKind::Sim,
            BackendArg::Mmap => BackendKind::Mmap,
        };
    }
    if let Some(device) = &cli.device {
        config.mmap.device = Some(device.clone());
    }
    if let Some(address) = cli.address {
        config.mmap.address = Some(address);
    }
    if let Some(priority) = cli.priority {
        config.loop_.priority = priority;
    }
    if let Some(cpu) = cli.cpu {
        config.loop_.cpu = Some(cpu);
    }
    if cli.require_rt {
        config.loop_.require_rt = true;
    }
    if cli.start_disabled {
        config.start_enabled = Some(false);
    }
    Ok((config.validate()?, source))
}

/// CLOCK_MONOTONIC − CLOCK_REALTIME now, ns: how tick times map to wall time.
#[allow(clippy::unnecessary_cast)] // time_t is i32 on armv7
fn monotonic_minus_realtime_ns() -> i64 {
    use nix::time::{ClockId, clock_gettime};
    let ns = |clock| {
        clock_gettime(clock)
            // time_t is i32 on armv7: widen before the product overflows it.
            .map(|t| t.tv_sec() as i64 * 1_000_000_000 + t.tv_nsec() as i64)
            .unwrap_or(0)
    };
    ns(ClockId::CLOCK_MONOTONIC) - ns(ClockId::CLOCK_REALTIME)
}
