//! Checks of the machine: kernel, RT throttling, CPU frequency governor,
//! CPU isolation, and the cgroup's real-time budget.

use std::io::Read;

use super::{Check, SysRoot, Verdict, check, parse_cpu_list};

pub fn kernel(root: &SysRoot) -> Check {
    let release = root.read("/proc/sys/kernel/osrelease").unwrap_or_default();
    let version = root.read("/proc/sys/kernel/version").unwrap_or_default();
    let described = format!("{release} {version}").trim().to_string();
    if root.read("/sys/kernel/realtime").as_deref() == Some("1") || version.contains("PREEMPT_RT") {
        return check(
            "kernel",
            Verdict::Ok,
            format!("PREEMPT_RT ({described})"),
            "",
        );
    }
    check(
        "kernel",
        Verdict::Warn,
        format!("not PREEMPT_RT ({described}): wake-up latency has no bound"),
        "boot a PREEMPT_RT kernel (Debian: apt install linux-image-rt-amd64)",
    )
}

pub fn rt_throttling(root: &SysRoot) -> Check {
    let runtime = root
        .read("/proc/sys/kernel/sched_rt_runtime_us")
        .and_then(|text| text.parse::<i64>().ok());
    let period = root
        .read("/proc/sys/kernel/sched_rt_period_us")
        .and_then(|text| text.parse::<i64>().ok())
        .filter(|&period| period > 0);
    match (runtime, period) {
        (Some(-1), _) => check(
            "RT throttling",
            Verdict::Ok,
            "off (sched_rt_runtime_us = -1): nothing limits the loop, nor a runaway RT task".into(),
            "",
        ),
        (Some(0), _) => check(
            "RT throttling",
            Verdict::Fail,
            "sched_rt_runtime_us = 0: real-time tasks get no CPU time at all".into(),
            "sysctl -w kernel.sched_rt_runtime_us=950000",
        ),
        (Some(runtime), Some(period)) if runtime * 10 >= period * 5 => check(
            "RT throttling",
            Verdict::Ok,
            format!(
                "real-time tasks may use {:.0} % of each {} ms, far more than the loop needs",
                runtime as f64 * 100.0 / period as f64,
                period / 1000
            ),
            "",
        ),
        (Some(runtime), Some(period)) => check(
            "RT throttling",
            Verdict::Warn,
            format!("real-time tasks may use only {runtime} of each {period} µs"),
            "sysctl -w kernel.sched_rt_runtime_us=950000",
        ),
        _ => check(
            "RT throttling",
            Verdict::Warn,
            "cannot read /proc/sys/kernel/sched_rt_runtime_us".into(),
            "run where /proc is mounted",
        ),
    }
}

/// The governor of `cpu`, or of every CPU when the loop is not pinned.
pub fn cpu_governor(root: &SysRoot, cpu: Option<usize>) -> Check {
    let cpus = match cpu {
        Some(cpu) => vec![cpu],
        None => root
            .read("/sys/devices/system/cpu/online")
            .and_then(|text| parse_cpu_list(&text))
            .unwrap_or_default(),
    };
    let mut slow = Vec::new();
    let mut seen = 0;
    for cpu in &cpus {
        if let Some(governor) = root.read(&format!(
            "/sys/devices/system/cpu/cpu{cpu}/cpufreq/scaling_governor"
        )) {
            seen += 1;
            if governor != "performance" {
                slow.push(format!("CPU {cpu}: {governor}"));
            }
        }
    }
    let which = match cpu {
        Some(cpu) => format!("CPU {cpu}"),
        None => "every CPU".to_string(),
    };
    if seen == 0 {
        check(
            "CPU governor",
            Verdict::Ok,
            format!("no cpufreq interface for {which}: the kernel does not scale its frequency"),
            "",
        )
    } else if slow.is_empty() {
        check(
            "CPU governor",
            Verdict::Ok,
            format!("performance on {which}"),
            "",
        )
    } else {
        check(
            "CPU governor",
            Verdict::Warn,
            format!(
                "{}: the clock drops when idle and wake-ups pay for ramping up",
                slow.join(", ")
            ),
            "cpupower frequency-set -g performance (or the kernel parameter cpufreq.default_governor=performance)",
        )
    }
}

pub fn cpu_isolation(root: &SysRoot, cpu: Option<usize>) -> Check {
    let Some(cpu) = cpu else {
        return check(
            "CPU isolation",
            Verdict::Warn,
            "the loop is not pinned: it shares every CPU with the rest of the system".into(),
            "set loop.cpu (or --cpu N) to a CPU booted with isolcpus=N nohz_full=N rcu_nocbs=N",
        );
    };
    let listed = |file: &str| {
        root.read(file)
            .and_then(|text| parse_cpu_list(&text))
            .is_some_and(|cpus| cpus.contains(&cpu))
    };
    let isolated = listed("/sys/devices/system/cpu/isolated");
    let tickless = listed("/sys/devices/system/cpu/nohz_full");
    let advice = format!("boot with isolcpus={cpu} nohz_full={cpu} rcu_nocbs={cpu}");
    match (isolated, tickless) {
        (true, true) => check(
            "CPU isolation",
            Verdict::Ok,
            format!("CPU {cpu} is isolated (isolcpus) and tickless (nohz_full)"),
            "",
        ),
        (true, false) => check(
            "CPU isolation",
            Verdict::Warn,
            format!(
                "CPU {cpu} is isolated but not nohz_full: the scheduler tick still interrupts it"
            ),
            &advice,
        ),
        (false, true) => check(
            "CPU isolation",
            Verdict::Warn,
            format!("CPU {cpu} is nohz_full but not isolated: other tasks may be placed on it"),
            &advice,
        ),
        (false, false) => check(
            "CPU isolation",
            Verdict::Warn,
            format!("the loop is pinned to CPU {cpu}, which also runs other work"),
            &advice,
        ),
    }
}

/// With RT group scheduling, a cgroup may grant real-time tasks no time at
/// all: SCHED_FIFO is then refused (EPERM) even to root, which is how
/// systemd services commonly lose it.
pub fn cgroup_rt(root: &SysRoot, pid: u32) -> Check {
    let cgroups = root
        .read(&format!("/proc/{pid}/cgroup"))
        .unwrap_or_default();
    let cpu_path = cgroups.lines().find_map(|line| {
        let mut fields = line.splitn(3, ':');
        let (_, controllers, path) = (fields.next()?, fields.next()?, fields.next()?);
        controllers
            .split(',')
            .any(|controller| controller == "cpu")
            .then(|| path.to_string())
    });
    if let Some(path) = cpu_path {
        for mount in ["/sys/fs/cgroup/cpu", "/sys/fs/cgroup/cpu,cpuacct"] {
            let file = format!("{mount}{}/cpu.rt_runtime_us", path.trim_end_matches('/'));
            if let Some(runtime) = root.read(&file).and_then(|text| text.parse::<i64>().ok()) {
                return match runtime {
                    0 => check(
                        "cgroup RT time",
                        Verdict::Fail,
                        format!("cgroup {path} grants real-time tasks 0 µs: SCHED_FIFO is refused"),
                        "give the cgroup RT time (cpu.rt_runtime_us), or run the service in the root cpu cgroup",
                    ),
                    -1 => check(
                        "cgroup RT time",
                        Verdict::Ok,
                        format!("cgroup {path} does not limit real-time time"),
                        "",
                    ),
                    runtime => check(
                        "cgroup RT time",
                        Verdict::Ok,
                        format!("cgroup {path} grants real-time tasks {runtime} µs per period"),
                        "",
                    ),
                };
            }
        }
    }
    match kernel_option(root, "CONFIG_RT_GROUP_SCHED") {
        Some(true) => check(
            "cgroup RT time",
            Verdict::Warn,
            "the kernel has RT group scheduling, but this process's cgroup budget cannot be read"
                .into(),
            "if SCHED_FIFO is refused under systemd, give the service's cgroup cpu.rt_runtime_us",
        ),
        Some(false) => check(
            "cgroup RT time",
            Verdict::Ok,
            "RT group scheduling is not built into this kernel: cgroups cannot deny SCHED_FIFO"
                .into(),
            "",
        ),
        None => check(
            "cgroup RT time",
            Verdict::Ok,
            "no real-time budget on this process's cgroup".into(),
            "",
        ),
    }
}

/// A `CONFIG_…` option of the running kernel, from /proc/config.gz or
/// /boot/config-<release>; `None` when neither can be read.
fn kernel_option(root: &SysRoot, option: &str) -> Option<bool> {
    let text = read_gzip(root, "/proc/config.gz").or_else(|| {
        let release = root.read("/proc/sys/kernel/osrelease")?;
        root.read(&format!("/boot/config-{release}"))
    })?;
    let enabled = text
        .lines()
        .any(|line| line.strip_prefix(option) == Some("=y"));
    Some(enabled)
}

fn read_gzip(root: &SysRoot, absolute: &str) -> Option<String> {
    if !root.exists(absolute) {
        return None;
    }
    let file = std::fs::File::open(root.path(absolute)).ok()?;
    let mut text = String::new();
    // A kernel config is a few hundred KiB; more than 4 MiB is not one.
    flate2::read::GzDecoder::new(file)
        .take(4 << 20)
        .read_to_string(&mut text)
        .ok()?;
    Some(text)
}
