//! Stator heating. The piezoceramic's losses grow with the vibration it is
//! driven to, so the temperature rise follows the drive level with a first
//! order lag of minutes: τ_th·dΔT/dt = ΔT_full·p − ΔT, p = sin|φ| while
//! driven. The paper's conclusion names temperature rise as what makes the
//! motor's characteristics vary, and its reference [5] (Senjyu et al.)
//! compensates a dead-zone that changes with drive conditions; here speed
//! falls and the dead-zone widens linearly in ΔT, with coefficients chosen
//! in the range DESIGN.md §2 calls plausible (10–30 % over minutes), not
//! measured.

use super::params::MotorParams;

#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ThermalState {
    /// Stator temperature above ambient, kelvin.
    pub rise_k: f64,
}

impl ThermalState {
    /// Advances the temperature over `dt_s` at drive level `drive` ∈ [0, 1].
    pub fn advance(&mut self, params: &MotorParams, dt_s: f64, drive: f64) {
        let target = params.thermal_rise_full_drive_k * drive.clamp(0.0, 1.0);
        let decay = (-dt_s / params.thermal_time_constant_s).exp();
        self.rise_k = target + (self.rise_k - target) * decay;
    }

    /// Max speed at this temperature, degrees per second.
    pub fn max_speed(&self, params: &MotorParams) -> f64 {
        params.max_speed_deg_per_s * (1.0 - params.speed_loss_per_k * self.rise_k)
    }

    /// Dead-zone at this temperature, degrees.
    pub fn dead_zone(&self, params: &MotorParams) -> f64 {
        params.dead_zone_deg * (1.0 + params.dead_zone_growth_per_k * self.rise_k)
    }
}
