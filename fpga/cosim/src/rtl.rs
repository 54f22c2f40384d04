//! The Verilated usm_core (csrc/cosim.cpp): AXI4-Lite transactions, clocks,
//! the encoder pins, and what the drive outputs did.

use std::ptr::NonNull;

/// The core's clock in this build (USM_COSIM_CLK_MHZ at build time).
pub const CLK_HZ: u64 = parse_u64(env!("USM_COSIM_CLK_HZ"));
/// The build's encoder glitch filter, clocks.
pub const ENC_FILTER_CLKS: u64 = parse_u64(env!("USM_COSIM_ENC_FILTER_CLKS"));
/// The build's highest drive frequency (F_MAX_HZ).
pub const F_MAX_HZ: u64 = parse_u64(env!("USM_COSIM_F_MAX_HZ"));

const fn parse_u64(text: &str) -> u64 {
    let bytes = text.as_bytes();
    let mut value = 0u64;
    let mut i = 0;
    while i < bytes.len() {
        value = value * 10 + (bytes[i] - b'0') as u64;
        i += 1;
    }
    value
}

/// Clocks a transaction may take before the slave counts as hung.
const AXI_LIMIT_CLOCKS: u32 = 64;

#[repr(C)]
struct Opaque {
    _private: [u8; 0],
}

/// What the RTL did since the last [`Rtl::take`].
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct Stats {
    /// Rising clock edges since the model was made.
    pub clock: u64,
    /// Periods of phase_b whose phase to phase_a was measured.
    pub b_rises: u64,
    pub phase_sum_deg: f64,
    pub phase_min_deg: f64,
    pub phase_max_deg: f64,
    /// Edges on phase_a, phase_a_n, phase_b, phase_b_n.
    pub output_edges: u64,
    pub last_output_edge_clock: u64,
    pub drive_active_fell_clock: u64,
    pub drive_active_rose_clock: u64,
    /// Bit 0 phase_a, 1 phase_a_n, 2 phase_b, 3 phase_b_n, 4 drive_active.
    pub outputs: u32,
    /// The count the encoder pins show (unwrapped).
    pub encoder_count: i64,
    pub encoder_edges: u64,
}

unsafe extern "C" {
    fn cosim_new(encoder_spacing_clocks: u32) -> *mut Opaque;
    fn cosim_free(c: *mut Opaque);
    fn cosim_clk_hz() -> u64;
    fn cosim_reset(c: *mut Opaque, clocks: u32);
    fn cosim_run(c: *mut Opaque, clocks: u64);
    fn cosim_clock(c: *mut Opaque) -> u64;
    fn cosim_write(c: *mut Opaque, addr: u32, data: u32, limit: u32, done_clock: *mut u64) -> i32;
    fn cosim_read(c: *mut Opaque, addr: u32, data: *mut u32, limit: u32) -> i32;
    fn cosim_set_encoder_target(c: *mut Opaque, target: i64);
    fn cosim_set_index(c: *mut Opaque, enabled: i32, at: i64, rev: i64);
    fn cosim_set_pins(c: *mut Opaque, bits: u32);
    fn cosim_take(c: *mut Opaque, stats: *mut Stats);
}

pub struct Rtl {
    model: NonNull<Opaque>,
}

impl Rtl {
    /// A fresh model, held in reset for 16 clocks and released. Quadrature
    /// edges are spaced by `encoder_spacing_clocks` at least.
    pub fn new(encoder_spacing_clocks: u32) -> Result<Rtl, String> {
        // SAFETY: plain constructor; the pointer is owned here and freed in Drop.
        let model = NonNull::new(unsafe { cosim_new(encoder_spacing_clocks) })
            .ok_or("the Verilated model could not be made")?;
        // SAFETY: a live model.
        let built_hz = unsafe { cosim_clk_hz() };
        if built_hz != CLK_HZ {
            return Err(format!(
                "the C++ model was built for {built_hz} Hz, the Rust side for {CLK_HZ} Hz"
            ));
        }
        let rtl = Rtl { model };
        // SAFETY: a live model.
        unsafe { cosim_reset(rtl.model.as_ptr(), 16) };
        Ok(rtl)
    }

    /// Rising edges so far.
    pub fn clock(&mut self) -> u64 {
        // SAFETY: a live model.
        unsafe { cosim_clock(self.model.as_ptr()) }
    }

    pub fn run(&mut self, clocks: u64) {
        // SAFETY: a live model, used from this thread only.
        unsafe { cosim_run(self.model.as_ptr(), clocks) }
    }

    /// An AXI4-Lite write of a full word; the clock of the edge at which it
    /// took effect.
    pub fn write(&mut self, offset: u32, value: u32) -> Result<u64, String> {
        let mut done = 0u64;
        // SAFETY: a live model; `done` outlives the call.
        let resp = unsafe {
            cosim_write(
                self.model.as_ptr(),
                offset,
                value,
                AXI_LIMIT_CLOCKS,
                &mut done,
            )
        };
        match resp {
            0 => Ok(done),
            -1 => Err(format!(
                "AXI write to {offset:#05x}: no response within {AXI_LIMIT_CLOCKS} clocks"
            )),
            other => Err(format!("AXI write to {offset:#05x}: BRESP {other}")),
        }
    }

    pub fn read(&mut self, offset: u32) -> Result<u32, String> {
        let mut value = 0u32;
        // SAFETY: a live model; `value` outlives the call.
        let resp = unsafe { cosim_read(self.model.as_ptr(), offset, &mut value, AXI_LIMIT_CLOCKS) };
        match resp {
            0 => Ok(value),
            -1 => Err(format!(
                "AXI read of {offset:#05x}: no response within {AXI_LIMIT_CLOCKS} clocks"
            )),
            other => Err(format!("AXI read of {offset:#05x}: RRESP {other}")),
        }
    }

    pub fn set_encoder_target(&mut self, counts: i64) {
        // SAFETY: a live model.
        unsafe { cosim_set_encoder_target(self.model.as_ptr(), counts) }
    }

    /// The index pin is high while the encoder is at `at` (mod `rev`).
    pub fn set_index(&mut self, at: Option<i64>, rev: i64) {
        // SAFETY: a live model.
        unsafe {
            cosim_set_index(
                self.model.as_ptr(),
                i32::from(at.is_some()),
                at.unwrap_or(0),
                rev,
            )
        }
    }

    /// Bit 0 limit_neg, 1 limit_pos, 2 home_sw (1 = pressed); 3 drive
    /// fault, 4 e-stop (1 = asserted).
    pub fn set_pins(&mut self, bits: u32) {
        // SAFETY: a live model.
        unsafe { cosim_set_pins(self.model.as_ptr(), bits) }
    }

    /// What happened since the last call (the per-chunk counts restart).
    pub fn take(&mut self) -> Stats {
        let mut stats = Stats::default();
        // SAFETY: a live model; `stats` is the C struct's layout.
        unsafe { cosim_take(self.model.as_ptr(), &mut stats) };
        stats
    }
}

impl Drop for Rtl {
    fn drop(&mut self) {
        // SAFETY: made by cosim_new, freed once.
        unsafe { cosim_free(self.model.as_ptr()) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::regfile::*;

    fn rtl() -> Rtl {
        Rtl::new(ENC_FILTER_CLKS as u32).expect("model")
    }

    fn us(micros: u64) -> u64 {
        micros * CLK_HZ / 1_000_000
    }

    #[test]
    fn reset_values_come_over_axi() {
        let mut rtl = rtl();
        assert_eq!(rtl.read(ID).unwrap(), ID_VALUE);
        assert_eq!(rtl.read(VERSION).unwrap(), 0x0001_0001);
        assert_eq!(rtl.read(DRIVE_FREQUENCY_HZ).unwrap(), 51_500);
        assert_eq!(rtl.read(WATCHDOG_TIMEOUT_US).unwrap(), 10_000);
        assert_eq!(rtl.read(STATUS).unwrap(), 0);
        rtl.write(PHASE_COMMAND, 0x1234_5678).unwrap();
        assert_eq!(rtl.read(PHASE_COMMAND).unwrap(), 0x1234_5678);
    }

    #[test]
    fn an_axi_write_takes_2_clocks_to_take_effect_and_a_read_3() {
        let mut rtl = rtl();
        let before = rtl.clock();
        let done = rtl.write(PHASE_COMMAND, 5).unwrap();
        assert_eq!(done - before, 2, "BVALID on the second edge");
        assert_eq!(rtl.clock() - before, 3, "and the B handshake");
        let before = rtl.clock();
        assert_eq!(rtl.read(PHASE_COMMAND).unwrap(), 5);
        assert_eq!(rtl.clock() - before, 3);
    }

    #[test]
    fn a_chunk_s_mean_phase_is_within_a_third_of_a_clock() {
        let mut rtl = rtl();
        let resolution = 360.0 * 51_500.0 / CLK_HZ as f64;
        let mut worst: f64 = 0.0;
        for phase in [3.0f64, 17.3, -61.0] {
            rtl.write(PHASE_COMMAND, ((phase * 65_536.0).round() as i32) as u32)
                .unwrap();
            rtl.write(CONTROL, 1).unwrap();
            rtl.run(us(500));
            rtl.take();
            for _ in 0..200 {
                rtl.run(us(100));
                let stats = rtl.take();
                let mean = stats.phase_sum_deg / stats.b_rises as f64;
                worst = worst.max((mean - phase).abs());
            }
            rtl.write(CONTROL, 0).unwrap();
            rtl.run(us(100));
        }
        assert!(worst < 0.3 * resolution, "worst chunk mean off by {worst}°");
        println!(
            "worst 100 µs chunk mean: {worst:.3}° ({:.3} clock)",
            worst / resolution
        );
    }

    #[test]
    fn the_measured_phase_is_the_command_on_average() {
        let mut rtl = rtl();
        let resolution = 360.0 * 51_500.0 / CLK_HZ as f64;
        for phase in [30.0f64, -45.0, 4.0, 90.0, -90.0] {
            rtl.write(PHASE_COMMAND, ((phase * 65_536.0).round() as i32) as u32)
                .unwrap();
            rtl.write(CONTROL, 1).unwrap();
            rtl.run(us(200));
            rtl.take();
            rtl.run(us(20_000));
            let stats = rtl.take();
            let mean = stats.phase_sum_deg / stats.b_rises as f64;
            assert!(
                (mean - phase).abs() < 0.05 * resolution,
                "{phase}°: mean {mean}° over {} periods",
                stats.b_rises
            );
            // Each period within one clock of the command.
            assert!(stats.phase_min_deg > phase - resolution, "{stats:?}");
            assert!(stats.phase_max_deg < phase + resolution, "{stats:?}");
            assert!((1020..=1040).contains(&stats.b_rises), "{stats:?}");
            rtl.write(CONTROL, 0).unwrap();
            rtl.run(us(100));
        }
    }

    #[test]
    fn quadrature_edges_count_in_the_rtl() {
        let mut rtl = rtl();
        rtl.set_encoder_target(1000);
        rtl.run(1000 * ENC_FILTER_CLKS + 100);
        assert_eq!(rtl.read(ENCODER_COUNT).unwrap(), 1000);
        rtl.set_encoder_target(-5);
        rtl.run(1005 * ENC_FILTER_CLKS + 100);
        assert_eq!(rtl.read(ENCODER_COUNT).unwrap(), -5i32 as u32);
        assert_eq!(rtl.read(STATUS).unwrap() & STATUS_ENCODER_FAULT, 0);
    }

    #[test]
    fn the_index_pin_latches_index_count() {
        let mut rtl = rtl();
        rtl.set_index(Some(300), 10_000);
        rtl.set_encoder_target(500);
        rtl.run(500 * ENC_FILTER_CLKS + 100);
        assert_eq!(rtl.read(INDEX_EVENTS).unwrap(), 1);
        assert_eq!(rtl.read(INDEX_COUNT).unwrap(), 300);
    }

    #[test]
    fn the_watchdog_trips_timeout_plus_4_clocks_after_the_last_kick() {
        let mut rtl = rtl();
        rtl.write(WATCHDOG_TIMEOUT_US, 100).unwrap();
        rtl.write(PHASE_COMMAND, 45 << 16).unwrap();
        rtl.write(CONTROL, 3).unwrap();
        let mut kick = 0;
        for value in 1..=5 {
            rtl.run(us(50));
            kick = rtl.write(WATCHDOG_KICK, value).unwrap();
        }
        assert_eq!(rtl.read(STATUS).unwrap(), 1, "driving");
        rtl.run(us(300));
        let stats = rtl.take();
        assert_eq!(stats.drive_active_fell_clock - kick, us(100) + 4);
        assert!(stats.last_output_edge_clock <= stats.drive_active_fell_clock);
        assert_eq!(stats.outputs, 0, "outputs off");
        assert_eq!(rtl.read(STATUS).unwrap(), STATUS_WATCHDOG_TRIPPED);
    }
}
