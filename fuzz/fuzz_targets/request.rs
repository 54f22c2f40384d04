//! Command requests as they arrive over IPC, any bytes: validation refuses
//! or accepts them without panicking, an accepted target is within the soft
//! limits, and the loop applies any accepted command and ticks on.
#![no_main]

use libfuzzer_sys::fuzz_target;
use usm_shm_schema::{CommandRequest, Mode};
use usmd::commands::CommandRules;
use usm_control::{ControllerConfig, SelfTuningController};
use usmd::backend::SimBackend;
use usmd::loop_body::{LoopBody, LoopCommand, LoopSettings, TickTiming};
use usm_control::motor::MotorParams;
use usmd::motion_config::MotionConfig;
use usmd::supervisor::SupervisorConfig;

fn u32_at(data: &[u8], at: usize) -> u32 {
    let mut bytes = [0u8; 4];
    for (i, byte) in bytes.iter_mut().enumerate() {
        *byte = data.get(at + i).copied().unwrap_or(0);
    }
    u32::from_le_bytes(bytes)
}

fn f64_at(data: &[u8], at: usize) -> f64 {
    f64::from_bits(u64::from(u32_at(data, at)) | u64::from(u32_at(data, at + 4)) << 32)
}

fuzz_target!(|data: &[u8]| {
    let request = CommandRequest {
        value: f64_at(data, 0),
        velocity: f64_at(data, 29),
        acceleration: f64_at(data, 37),
        jerk: f64_at(data, 45),
        schema_version: u32_at(data, 8),
        kind: u32_at(data, 12),
        unit: u32_at(data, 16),
        velocity_unit: u32_at(data, 53),
        acceleration_unit: u32_at(data, 57),
        jerk_unit: u32_at(data, 61),
        frequency_hz: f64_at(data, 65),
        offset: f64_at(data, 73),
        duration_s: f64_at(data, 81),
        stream_id: u64::from(u32_at(data, 101)),
        waveform: u32_at(data, 89),
        offset_unit: u32_at(data, 93),
        offset_given: u32_at(data, 97) & 1,
        reserved: u32_at(data, 20),
    };
    let mode = match data.get(24).copied().unwrap_or(0) % 3 {
        0 => Mode::Enabled,
        1 => Mode::Disabled,
        _ => Mode::Fault,
    };
    let setpoint = i64::from(u32_at(data, 25) as i32);
    let limits = SupervisorConfig {
        min_position_counts: -100_000,
        max_position_counts: 100_000,
        ..SupervisorConfig::default()
    };
    let rules = CommandRules::new(10_000, &limits, &MotionConfig::default());
    let Ok(command) = rules.validate(&request, mode, setpoint, 1) else {
        return;
    };
    if let LoopCommand::SetpointAbsolute { counts, .. }
    | LoopCommand::Move {
        target_counts: counts,
        ..
    } = command
    {
        assert!(limits.allows(counts));
    }
    if let LoopCommand::Track { wave, .. } = command {
        let lowest = wave.center_counts - wave.amplitude_counts;
        let highest = wave.center_counts + wave.amplitude_counts;
        assert!(lowest >= limits.min_position_counts as f64 - 1.0);
        assert!(highest <= limits.max_position_counts as f64 + 1.0);
        assert!(wave.frequency_hz > 0.0 && wave.duration_s > 0.0);
    }
    let Ok(backend) = SimBackend::from_params(MotorParams::default(), 1_024_000) else {
        return;
    };
    let Ok(controller) = SelfTuningController::new(ControllerConfig::default()) else {
        return;
    };
    let settings = LoopSettings {
        supervisor: limits,
        ..LoopSettings::new(1_024_000, true)
    };
    let mut body = LoopBody::new(backend, controller, settings);
    let mut sample = usm_shm_schema::StateSample::default();
    for tick in 0..3u64 {
        body.apply(command);
        let timing = TickTiming {
            tick,
            timestamp_ns: tick * 1_024_000,
            elapsed_periods: u32::from(tick > 0),
            wakeup_latency_ns: 0,
            overruns: 0,
        };
        body.tick(&timing, &mut sample);
    }
    assert!(limits.allows(sample.setpoint_counts));
});
