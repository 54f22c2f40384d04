//! The loud start-up function of the loop thread, done once before the first
//! tick (ros2_control style): lock memory, switch to SCHED_FIFO, pin to a
//! CPU, prefault the stack. Each step that fails is reported; with
//! `require_rt` a failure is fatal, otherwise the daemon runs without it.

use nix::sched::{CpuSet, sched_setaffinity};
use nix::sys::mman::{MlockAllFlags, mlockall};
use nix::sys::signal::{SigSet, SigmaskHow, Signal, pthread_sigmask};
use nix::unistd::Pid;
use thiserror::Error;
use thread_priority::{
    RealtimeThreadSchedulePolicy, ThreadPriority, ThreadPriorityValue, ThreadSchedulePolicy,
    set_thread_priority_and_policy, thread_native_id, thread_schedule_policy_param,
};

/// Stack the loop may touch, prefaulted so that no page fault lands in a tick.
const STACK_PREFAULT_BYTES: usize = 256 * 1024;

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RtOptions {
    /// SCHED_FIFO priority, 1–99.
    pub priority: u8,
    /// CPU to pin the loop thread to.
    pub cpu: Option<usize>,
    /// Refuse to run without SCHED_FIFO and locked memory.
    pub require_rt: bool,
}

impl Default for RtOptions {
    fn default() -> Self {
        RtOptions {
            priority: 80,
            cpu: None,
            require_rt: false,
        }
    }
}

/// What the setup achieved, for the start-up log.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RtReport {
    /// Kernel thread id of the thread that was set up.
    pub thread_id: u32,
    pub memory_locked: bool,
    /// The lock covers later mappings too (MCL_FUTURE).
    pub future_locked: bool,
    /// Achieved SCHED_FIFO priority, if any.
    pub fifo_priority: Option<u8>,
    pub pinned_cpu: Option<usize>,
    /// One line per step that did not work, saying what to change.
    pub problems: Vec<String>,
}

impl RtReport {
    pub fn is_real_time(&self) -> bool {
        self.memory_locked && self.fifo_priority.is_some()
    }
}

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum RtSetupError {
    #[error("priority {0} is not accepted: use 1 to 99")]
    Priority(u8),
    #[error("--cpu {cpu} is not accepted: this machine has CPUs 0 to {last}")]
    Cpu { cpu: usize, last: usize },
    #[error("real-time setup failed and --require-rt was given: {}", .0.join("; "))]
    Required(Vec<String>),
}

impl RtOptions {
    pub fn validate(&self) -> Result<(), RtSetupError> {
        if !(1..=99).contains(&self.priority) {
            return Err(RtSetupError::Priority(self.priority));
        }
        if let Some(cpu) = self.cpu {
            let count = std::thread::available_parallelism().map_or(1, |n| n.get());
            let online = online_cpus().unwrap_or(count);
            if cpu >= online {
                return Err(RtSetupError::Cpu {
                    cpu,
                    last: online.saturating_sub(1),
                });
            }
        }
        Ok(())
    }
}

/// Makes the calling thread the real-time loop thread.
pub fn prepare_current_thread(options: &RtOptions) -> Result<RtReport, RtSetupError> {
    options.validate()?;
    let mut report = RtReport {
        thread_id: nix::unistd::gettid().as_raw().unsigned_abs(),
        ..RtReport::default()
    };
    lock_memory(&mut report);
    if let Some(cpu) = options.cpu {
        pin_to_cpu(cpu, &mut report);
    }
    switch_to_fifo(options.priority, &mut report)?;
    block_termination_signals(&mut report);
    prefault_stack();

    if options.require_rt && !report.problems.is_empty() {
        return Err(RtSetupError::Required(report.problems));
    }
    Ok(report)
}

fn lock_memory(report: &mut RtReport) {
    // Everything the loop touches exists by now (its stack, the body, the
    // queues), so locking the current mappings covers the loop. Future
    // mappings are locked too only where no limit applies: under a finite
    // RLIMIT_MEMLOCK, MCL_FUTURE would make the main thread's later mmaps
    // (a subscriber connecting, heap growth) fail once the limit is reached.
    let future = memlock_unlimited();
    let flags = if future {
        MlockAllFlags::MCL_CURRENT | MlockAllFlags::MCL_FUTURE
    } else {
        MlockAllFlags::MCL_CURRENT
    };
    match mlockall(flags) {
        Ok(()) => {
            report.memory_locked = true;
            report.future_locked = future;
        }
        Err(errno) => report.problems.push(format!(
            "memory not locked (mlockall: {errno}): page faults may stall the loop; \
             run as root, grant CAP_IPC_LOCK, or raise LimitMEMLOCK"
        )),
    }
}

fn pin_to_cpu(cpu: usize, report: &mut RtReport) {
    let mut set = CpuSet::new();
    let pinned = set
        .set(cpu)
        .and_then(|()| sched_setaffinity(Pid::from_raw(0), &set));
    match pinned {
        Ok(()) => report.pinned_cpu = Some(cpu),
        Err(errno) => report.problems.push(format!(
            "not pinned to CPU {cpu} (sched_setaffinity: {errno})"
        )),
    }
}

/// SCHED_FIFO at `priority`; only a priority out of range is an error, a
/// refusal is a problem in the report.
fn switch_to_fifo(priority: u8, report: &mut RtReport) -> Result<(), RtSetupError> {
    let policy = ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo);
    let fifo = ThreadPriorityValue::try_from(priority)
        .map_err(|_| RtSetupError::Priority(priority))
        .map(ThreadPriority::Crossplatform)?;
    match set_thread_priority_and_policy(thread_native_id(), fifo, policy) {
        Ok(()) => match achieved_fifo_priority() {
            Some(achieved) => report.fifo_priority = Some(achieved),
            None => report
                .problems
                .push("SCHED_FIFO was set but the thread does not report it".to_string()),
        },
        Err(error) => {
            let cause = match error {
                thread_priority::Error::OS(code) => nix::errno::Errno::from_raw(code).to_string(),
                other => format!("{other:?}"),
            };
            report.problems.push(format!(
                "no SCHED_FIFO priority {priority} ({cause}): the loop runs with normal \
                 scheduling; run as root, grant CAP_SYS_NICE, or raise LimitRTPRIO"
            ))
        }
    }
    Ok(())
}

/// Termination signals go to the main thread, never into a tick's sleep.
fn block_termination_signals(report: &mut RtReport) {
    let mut signals = SigSet::empty();
    for signal in [
        Signal::SIGINT,
        Signal::SIGTERM,
        Signal::SIGHUP,
        Signal::SIGQUIT,
    ] {
        signals.add(signal);
    }
    if let Err(errno) = pthread_sigmask(SigmaskHow::SIG_BLOCK, Some(&signals), None) {
        report.problems.push(format!(
            "termination signals not blocked on the loop thread ({errno})"
        ));
    }
}

/// The FIFO priority the kernel says this thread has, if it is FIFO at all.
fn achieved_fifo_priority() -> Option<u8> {
    let (policy, params) = thread_schedule_policy_param(thread_native_id()).ok()?;
    match policy {
        ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo) => {
            u8::try_from(params.sched_priority).ok()
        }
        _ => None,
    }
}

#[inline(never)]
fn prefault_stack() {
    let mut block = [0u8; STACK_PREFAULT_BYTES];
    // black_box keeps the writes from being optimised away.
    for byte in block.iter_mut().step_by(4096) {
        *byte = 1;
    }
    std::hint::black_box(&mut block);
}

/// True when locking memory is not capped: CAP_IPC_LOCK in the effective
/// set, or RLIMIT_MEMLOCK unlimited.
fn memlock_unlimited() -> bool {
    const CAP_IPC_LOCK: u32 = 14;
    let capable = std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|status| {
            let hex = status
                .lines()
                .find_map(|line| line.strip_prefix("CapEff:"))?;
            u64::from_str_radix(hex.trim(), 16).ok()
        })
        .is_some_and(|caps| caps & (1 << CAP_IPC_LOCK) != 0);
    let unlimited = nix::sys::resource::getrlimit(nix::sys::resource::Resource::RLIMIT_MEMLOCK)
        .is_ok_and(|(soft, _)| soft == nix::sys::resource::RLIM_INFINITY);
    capable || unlimited
}

fn online_cpus() -> Option<usize> {
    let text = std::fs::read_to_string("/sys/devices/system/cpu/online").ok()?;
    let last = text
        .trim()
        .split(',')
        .filter_map(|range| range.rsplit('-').next()?.parse::<usize>().ok())
        .max()?;
    Some(last + 1)
}
