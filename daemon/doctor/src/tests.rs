//! Each check against a prepared /proc and /sys tree, and once against this machine.

use super::*;

/// A temporary tree standing in for "/", removed on drop.
struct FakeRoot(std::path::PathBuf);

impl FakeRoot {
    fn new(name: &str) -> FakeRoot {
        let dir = std::env::temp_dir().join(format!("usm-doctor-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        FakeRoot(dir)
    }

    fn file(&self, absolute: &str, text: &str) -> &FakeRoot {
        let path = self.0.join(absolute.trim_start_matches('/'));
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
        self
    }

    fn root(&self) -> SysRoot {
        SysRoot::at(&self.0)
    }
}

impl Drop for FakeRoot {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A stat line with `policy` and `priority` in fields 41 and 40.
fn stat_line(policy: u32, priority: u32) -> String {
    let mut fields: Vec<String> = (3..=52).map(|_| "0".to_string()).collect();
    fields[0] = "S".into();
    fields[37] = priority.to_string();
    fields[38] = policy.to_string();
    format!("4242 (usmd (loop)) {}\n", fields.join(" "))
}

fn facts() -> LoopThreadFacts {
    LoopThreadFacts {
        pid: 10,
        tid: 4242,
        requested_priority: 80,
        pinned_cpu: Some(1),
        memory_locked: true,
        future_locked: false,
    }
}

#[test]
fn kernel_is_recognised_as_preempt_rt_or_not() {
    let rt = FakeRoot::new("rt");
    rt.file("/sys/kernel/realtime", "1\n")
        .file("/proc/sys/kernel/osrelease", "6.1.0-28-rt-amd64\n");
    assert_eq!(kernel(&rt.root()).verdict, Verdict::Ok);
    let plain = FakeRoot::new("plain");
    plain
        .file("/proc/sys/kernel/osrelease", "6.1.0-28-amd64\n")
        .file(
            "/proc/sys/kernel/version",
            "#1 SMP PREEMPT_DYNAMIC Debian\n",
        );
    let verdict = kernel(&plain.root());
    assert_eq!(verdict.verdict, Verdict::Warn);
    assert!(verdict.advice.contains("linux-image-rt"), "{verdict:?}");
}

#[test]
fn loop_scheduling_is_read_back_from_the_thread() {
    let tree = FakeRoot::new("sched");
    tree.file("/proc/10/task/4242/stat", &stat_line(1, 80));
    assert_eq!(loop_scheduling(&tree.root(), &facts()).verdict, Verdict::Ok);
    tree.file("/proc/10/task/4242/stat", &stat_line(1, 20));
    assert_eq!(
        loop_scheduling(&tree.root(), &facts()).verdict,
        Verdict::Warn
    );
    tree.file("/proc/10/task/4242/stat", &stat_line(0, 0));
    let other = loop_scheduling(&tree.root(), &facts());
    assert_eq!(other.verdict, Verdict::Fail);
    assert!(other.finding.contains("SCHED_OTHER"), "{other:?}");
    assert!(other.advice.contains("LimitRTPRIO"), "{other:?}");
}

#[test]
fn memory_lock_needs_both_the_call_and_locked_pages() {
    let tree = FakeRoot::new("mem");
    tree.file("/proc/10/status", "Name:\tusmd\nVmLck:\t   40960 kB\n");
    assert_eq!(loop_memory(&tree.root(), &facts()).verdict, Verdict::Ok);
    let unlocked = LoopThreadFacts {
        memory_locked: false,
        ..facts()
    };
    let check = loop_memory(&tree.root(), &unlocked);
    assert_eq!(check.verdict, Verdict::Fail);
    assert!(check.advice.contains("LimitMEMLOCK"), "{check:?}");
}

#[test]
fn throttling_governor_and_isolation() {
    let tree = FakeRoot::new("host");
    tree.file("/proc/sys/kernel/sched_rt_runtime_us", "950000")
        .file("/proc/sys/kernel/sched_rt_period_us", "1000000")
        .file("/sys/devices/system/cpu/online", "0-3")
        .file(
            "/sys/devices/system/cpu/cpu1/cpufreq/scaling_governor",
            "performance",
        )
        .file(
            "/sys/devices/system/cpu/cpu2/cpufreq/scaling_governor",
            "powersave",
        )
        .file("/sys/devices/system/cpu/isolated", "1-2")
        .file("/sys/devices/system/cpu/nohz_full", "1");
    let root = tree.root();
    assert_eq!(rt_throttling(&root).verdict, Verdict::Ok);
    assert_eq!(cpu_governor(&root, Some(1)).verdict, Verdict::Ok);
    assert_eq!(cpu_governor(&root, Some(2)).verdict, Verdict::Warn);
    assert_eq!(cpu_governor(&root, None).verdict, Verdict::Warn);
    assert_eq!(cpu_isolation(&root, Some(1)).verdict, Verdict::Ok);
    let half = cpu_isolation(&root, Some(2));
    assert_eq!(half.verdict, Verdict::Warn);
    assert!(half.advice.contains("nohz_full=2"), "{half:?}");
    assert_eq!(cpu_isolation(&root, None).verdict, Verdict::Warn);
    tree.file("/proc/sys/kernel/sched_rt_runtime_us", "0");
    assert_eq!(rt_throttling(&root).verdict, Verdict::Fail);
    tree.file("/proc/sys/kernel/sched_rt_runtime_us", "-1");
    assert_eq!(rt_throttling(&root).verdict, Verdict::Ok);
}

#[test]
fn a_cgroup_without_rt_time_fails() {
    let tree = FakeRoot::new("cgroup");
    tree.file(
        "/proc/10/cgroup",
        "4:memory:/x\n2:cpu,cpuacct:/system.slice/usmd.service\n0::/\n",
    )
    .file(
        "/sys/fs/cgroup/cpu,cpuacct/system.slice/usmd.service/cpu.rt_runtime_us",
        "0\n",
    );
    let check = cgroup_rt(&tree.root(), 10);
    assert_eq!(check.verdict, Verdict::Fail);
    assert!(check.finding.contains("usmd.service"), "{check:?}");
    tree.file(
        "/sys/fs/cgroup/cpu,cpuacct/system.slice/usmd.service/cpu.rt_runtime_us",
        "950000\n",
    );
    assert_eq!(cgroup_rt(&tree.root(), 10).verdict, Verdict::Ok);
}

#[test]
fn cpu_lists_parse() {
    assert_eq!(parse_cpu_list("1-3,6"), Some(vec![1, 2, 3, 6]));
    assert_eq!(parse_cpu_list(""), Some(vec![]));
    assert_eq!(parse_cpu_list("x"), None);
    assert_eq!(parse_cpu_list("3-1"), None);
}

#[test]
fn this_machine_gives_a_full_report_without_panicking() {
    let report = host_checks(&SysRoot::default(), None, std::process::id());
    assert_eq!(report.len(), 5);
    assert!(report.iter().all(|check| !check.finding.is_empty()));
}
