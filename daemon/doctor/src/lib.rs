//! The real-time self-check: whether this machine and this process really
//! give the loop real-time service, one [`Check`] per question, each with
//! what to change. The daemon runs it once its loop thread is set up, prints
//! it and publishes it; `usmctl doctor` shows it (or the host half alone).

mod host;
mod process;

use std::path::{Path, PathBuf};

pub use usm_shm_schema::{Check, DoctorReport, Verdict};

pub use host::{cgroup_rt, cpu_governor, cpu_isolation, kernel, rt_throttling};
pub use process::{LoopThreadFacts, loop_memory, loop_scheduling};

/// Where /proc and /sys are: "/" on a real system, a prepared tree in tests.
#[derive(Debug, Clone)]
pub struct SysRoot(PathBuf);

impl Default for SysRoot {
    fn default() -> Self {
        SysRoot(PathBuf::from("/"))
    }
}

impl SysRoot {
    pub fn at(root: impl Into<PathBuf>) -> SysRoot {
        SysRoot(root.into())
    }

    fn path(&self, absolute: &str) -> PathBuf {
        self.0.join(absolute.trim_start_matches('/'))
    }

    /// A file's text, trimmed; `None` when it cannot be read.
    fn read(&self, absolute: &str) -> Option<String> {
        std::fs::read_to_string(self.path(absolute))
            .ok()
            .map(|text| text.trim().to_string())
    }

    fn exists(&self, absolute: &str) -> bool {
        Path::exists(&self.path(absolute))
    }
}

/// The checks that need no daemon: kernel, throttling, governor, isolation
/// of `cpu` (the loop's CPU, if pinned), cgroup RT time of process `pid`.
pub fn host_checks(root: &SysRoot, cpu: Option<usize>, pid: u32) -> Vec<Check> {
    vec![
        kernel(root),
        rt_throttling(root),
        cpu_governor(root, cpu),
        cpu_isolation(root, cpu),
        cgroup_rt(root, pid),
    ]
}

/// The whole self-check of a running loop thread.
pub fn full_report(root: &SysRoot, facts: &LoopThreadFacts) -> DoctorReport {
    let mut checks = vec![loop_scheduling(root, facts), loop_memory(root, facts)];
    let mut host = host_checks(root, facts.pinned_cpu, facts.pid);
    // The kernel first: it decides what every other line is worth.
    checks.insert(0, host.remove(0));
    checks.extend(host);
    DoctorReport { checks }
}

fn check(name: &str, verdict: Verdict, finding: String, advice: &str) -> Check {
    Check {
        name: name.to_string(),
        verdict,
        finding,
        advice: advice.to_string(),
    }
}

/// Parses a kernel CPU list such as "1-3,6"; `None` if it is not one.
fn parse_cpu_list(text: &str) -> Option<Vec<usize>> {
    let mut cpus = Vec::new();
    for part in text.trim().split(',').filter(|part| !part.is_empty()) {
        match part.split_once('-') {
            Some((first, last)) => {
                let (first, last) = (first.parse::<usize>().ok()?, last.parse::<usize>().ok()?);
                if last < first || last - first > 4096 {
                    return None;
                }
                cpus.extend(first..=last);
            }
            None => cpus.push(part.parse().ok()?),
        }
    }
    Some(cpus)
}

#[cfg(test)]
mod tests;
