//! Checks of the running loop thread: the scheduling policy and priority the
//! kernel says it has (read back, not assumed), and locked memory.

use super::{Check, SysRoot, Verdict, check};

/// What the daemon knows about its loop thread.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LoopThreadFacts {
    pub pid: u32,
    /// Kernel thread id of the loop thread.
    pub tid: u32,
    /// The SCHED_FIFO priority the configuration asked for.
    pub requested_priority: u8,
    pub pinned_cpu: Option<usize>,
    /// mlockall succeeded, and whether it covers future mappings too.
    pub memory_locked: bool,
    pub future_locked: bool,
}

/// Scheduling policy and real-time priority of a thread, from its stat line.
fn thread_policy(root: &SysRoot, pid: u32, tid: u32) -> Option<(u32, u32)> {
    let stat = root.read(&format!("/proc/{pid}/task/{tid}/stat"))?;
    // The command name may hold spaces and parentheses: fields start after the last ')'.
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    // stat fields 40 (rt_priority) and 41 (policy); `fields` starts at field 3.
    let priority = fields.get(37)?.parse().ok()?;
    let policy = fields.get(38)?.parse().ok()?;
    Some((policy, priority))
}

fn policy_name(policy: u32) -> &'static str {
    match policy {
        0 => "SCHED_OTHER",
        1 => "SCHED_FIFO",
        2 => "SCHED_RR",
        3 => "SCHED_BATCH",
        5 => "SCHED_IDLE",
        6 => "SCHED_DEADLINE",
        _ => "an unknown policy",
    }
}

pub fn loop_scheduling(root: &SysRoot, facts: &LoopThreadFacts) -> Check {
    const NAME: &str = "loop scheduling";
    let Some((policy, priority)) = thread_policy(root, facts.pid, facts.tid) else {
        return check(
            NAME,
            Verdict::Fail,
            format!(
                "cannot read the loop thread's scheduling (thread {})",
                facts.tid
            ),
            "check that /proc is mounted and the daemon is running",
        );
    };
    let advice = "run as root, or give the service LimitRTPRIO=99 (or CAP_SYS_NICE); \
                  under systemd also check the cgroup RT time line";
    match policy {
        1 if priority == u32::from(facts.requested_priority) => check(
            NAME,
            Verdict::Ok,
            format!("SCHED_FIFO priority {priority} (thread {})", facts.tid),
            "",
        ),
        1 | 2 => check(
            NAME,
            Verdict::Warn,
            format!(
                "{} priority {priority}, not the configured SCHED_FIFO {} (thread {})",
                policy_name(policy),
                facts.requested_priority,
                facts.tid
            ),
            "raise LimitRTPRIO to the configured priority, or lower loop.priority",
        ),
        other => check(
            NAME,
            Verdict::Fail,
            format!(
                "{}: the loop competes with every process for the CPU (thread {})",
                policy_name(other),
                facts.tid
            ),
            advice,
        ),
    }
}

pub fn loop_memory(root: &SysRoot, facts: &LoopThreadFacts) -> Check {
    const NAME: &str = "memory lock";
    let status = root
        .read(&format!("/proc/{}/status", facts.pid))
        .unwrap_or_default();
    let field_kib = |name: &str| {
        status.lines().find_map(|line| {
            let value = line.strip_prefix(name)?.trim().strip_suffix("kB")?;
            value.trim().parse::<u64>().ok()
        })
    };
    let locked_kib = field_kib("VmLck:").unwrap_or(0);
    if !facts.memory_locked || locked_kib == 0 {
        return check(
            NAME,
            Verdict::Fail,
            "memory is not locked: a page fault can stall a tick for milliseconds".into(),
            "run as root, or give the service LimitMEMLOCK=infinity (or CAP_IPC_LOCK)",
        );
    }
    let mib = locked_kib as f64 / 1024.0;
    if facts.future_locked {
        check(
            NAME,
            Verdict::Ok,
            format!("{mib:.1} MiB locked, later mappings too"),
            "",
        )
    } else {
        check(
            NAME,
            Verdict::Ok,
            format!(
                "{mib:.1} MiB locked, everything the loop touches; later mappings are not \
                 (RLIMIT_MEMLOCK is finite)"
            ),
            "",
        )
    }
}
