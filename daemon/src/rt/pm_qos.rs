//! Keeps the CPUs out of deep idle states while the daemon runs, the way
//! cyclictest does: a waking core in a deep C-state (or a halted vCPU) adds
//! tens to hundreds of microseconds to every tick's wake-up. Writing a
//! latency target to `/dev/cpu_dma_latency` holds for as long as the file
//! stays open.

use std::fs::{File, OpenOptions};
use std::io::Write;

const PM_QOS_DEVICE: &str = "/dev/cpu_dma_latency";

/// Holds the PM QoS request; dropping it releases the request.
pub struct CpuLatencyGuard {
    _file: File,
    pub target_us: u32,
}

impl CpuLatencyGuard {
    /// Requests at most `target_us` µs of wake-up latency from idle states.
    pub fn request(target_us: u32) -> Result<CpuLatencyGuard, String> {
        let mut file = OpenOptions::new()
            .write(true)
            .open(PM_QOS_DEVICE)
            .map_err(|error| {
                format!(
                    "CPU idle states not limited ({PM_QOS_DEVICE}: {error}): wake-ups may be slower; run as root or grant write access"
                )
            })?;
        // The kernel takes a binary 32-bit value.
        file.write_all(&(target_us as i32).to_ne_bytes())
            .map_err(|error| {
                format!("CPU idle states not limited (writing {PM_QOS_DEVICE}: {error})")
            })?;
        Ok(CpuLatencyGuard {
            _file: file,
            target_us,
        })
    }
}
