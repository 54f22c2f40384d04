//! The start-up report of what real-time service the loop got: the short
//! verdict of the set-up itself, then the full self-check as one block,
//! which is also published for `usmctl doctor`.

use usm_doctor::{LoopThreadFacts, SysRoot, full_report};
use usm_shm_schema::{DoctorReport, DoctorSample, Verdict};
use usmd::ipc::TelemetryPublisher;
use usmd::rt::RtReport;

pub fn log_rt_report(report: &RtReport, priority: u8) {
    if report.is_real_time() && report.problems.is_empty() {
        tracing::info!(
            "real-time: SCHED_FIFO priority {}, memory locked{}",
            report.fifo_priority.unwrap_or(priority),
            report
                .pinned_cpu
                .map(|cpu| format!(", pinned to CPU {cpu}"))
                .unwrap_or_default()
        );
    } else {
        tracing::warn!(
            "NOT REAL-TIME — the loop runs, but its timing is not guaranteed: {} (use --require-rt to make this fatal)",
            report.problems.join("; ")
        );
    }
}

/// Runs the self-check of the loop thread just set up, logs it, publishes it.
pub fn run_self_check(
    report: &RtReport,
    priority: u8,
    publisher: &mut TelemetryPublisher,
) -> DoctorReport {
    let facts = LoopThreadFacts {
        pid: std::process::id(),
        tid: report.thread_id,
        requested_priority: priority,
        pinned_cpu: report.pinned_cpu,
        memory_locked: report.memory_locked,
        future_locked: report.future_locked,
    };
    let doctor = full_report(&SysRoot::default(), &facts);
    let block = doctor.to_text();
    match doctor.verdict() {
        Verdict::Ok => tracing::info!("real-time self-check:\n{}", block.trim_end()),
        Verdict::Warn => tracing::warn!("real-time self-check:\n{}", block.trim_end()),
        Verdict::Fail => tracing::error!("real-time self-check:\n{}", block.trim_end()),
    }
    match DoctorSample::new(&doctor, std::process::id()) {
        Some(sample) => publisher.publish_doctor(sample),
        None => tracing::warn!("the self-check is too large to publish; usmctl doctor lacks it"),
    }
    doctor
}
