//! Controller and plant flags shared by `usmd simulate` and `usmd reproduce`:
//! each overrides one key of the configuration (file or defaults).

use std::path::PathBuf;

use anyhow::Result;
use usm_control::motor::MotorParams;
use usm_control::{ControllerConfig, Law, U0History};
use usmd::config::Config;

#[derive(Debug, Clone, clap::Args)]
pub struct ControllerFlags {
    /// Model order n = deg A (1–4).
    #[arg(long)]
    pub n: Option<usize>,
    /// Model order m = deg B (0–3).
    #[arg(long)]
    pub m: Option<usize>,
    /// Control delay d in ticks (1–3).
    #[arg(long)]
    pub d: Option<usize>,
    /// Dead-zone gain Kp.
    #[arg(long, allow_hyphen_values = true)]
    pub kp: Option<f64>,
    /// Control weight λ.
    #[arg(long, allow_hyphen_values = true)]
    pub lambda: Option<f64>,
    /// RLS forgetting factor ρ.
    #[arg(long, allow_hyphen_values = true)]
    pub rho: Option<f64>,
    /// Control law.
    #[arg(long, value_enum)]
    pub law: Option<LawArg>,
    /// Which past u0 the estimator and the law use.
    #[arg(long, value_enum)]
    pub u0_history: Option<U0HistoryArg>,
    /// Learn the dead-zone online and add its inverse [default: on].
    #[arg(long, value_enum, value_name = "ON|OFF")]
    pub dead_zone_learning: Option<OnOff>,
    /// On a step, turn the drive off once the rotor would coast onto the
    /// target [default: on].
    #[arg(long, value_enum, value_name = "ON|OFF")]
    pub braking: Option<OnOff>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LawArg {
    /// The paper's eq. (3) as printed.
    Eq3,
    /// The exact minimiser of J.
    Strict,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum U0HistoryArg {
    /// The u0 the limited phase stands for (default).
    Applied,
    /// u0 before the ±90° limit: the paper as printed.
    Commanded,
}

#[derive(Debug, Clone, clap::Args)]
pub struct PlantFlags {
    /// Dead-zone of the simulated motor, degrees.
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub plant_dead_zone: Option<f64>,
    /// Speed at |φ| = 90°, degrees per second.
    #[arg(long, value_name = "DEG_PER_S", allow_hyphen_values = true)]
    pub plant_max_speed: Option<f64>,
    /// Speed lag time constant, milliseconds.
    #[arg(long, value_name = "MS", allow_hyphen_values = true)]
    pub plant_lag: Option<f64>,
    /// Stator heating (speed falls, dead-zone widens).
    #[arg(long, value_enum, value_name = "ON|OFF")]
    pub plant_thermal: Option<OnOff>,
    /// Constant load, fraction of the 90° speed it takes away (−1 to 1).
    #[arg(long, value_name = "FRACTION", allow_hyphen_values = true)]
    pub plant_load: Option<f64>,
    /// Encoder read noise, standard deviation in counts.
    #[arg(long, value_name = "COUNTS", allow_hyphen_values = true)]
    pub plant_noise: Option<f64>,
    /// Seed of the plant's noise generator.
    #[arg(long)]
    pub seed: Option<u64>,
    /// TOML file whose [controller] and [motor] sections are the starting point.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum OnOff {
    On,
    Off,
}

/// The configuration the flags describe, checked.
pub fn resolve(
    plant: &PlantFlags,
    controller: &ControllerFlags,
) -> Result<(MotorParams, ControllerConfig)> {
    let config = resolve_config(plant, controller)?;
    Ok((config.motor, config.controller))
}

/// The whole configuration (file or defaults) with the flags applied to
/// its motor and controller.
pub fn resolve_config(plant: &PlantFlags, controller: &ControllerFlags) -> Result<Config> {
    let mut config = match &plant.config {
        Some(path) => Config::load(path)?,
        None => Config::default(),
    };
    let mut motor = config.motor;
    let overrides = [
        (plant.plant_dead_zone, &mut motor.dead_zone_deg),
        (plant.plant_max_speed, &mut motor.max_speed_deg_per_s),
        (plant.plant_lag, &mut motor.lag_ms),
        (plant.plant_load, &mut motor.load_fraction),
        (plant.plant_noise, &mut motor.encoder_noise_counts),
    ];
    for (value, slot) in overrides {
        if let Some(value) = value {
            *slot = value;
        }
    }
    if let Some(thermal) = plant.plant_thermal {
        motor.thermal_drift = thermal == OnOff::On;
    }
    if let Some(seed) = plant.seed {
        motor.seed = seed;
    }
    motor.validate()?;

    let mut section = config.controller;
    for (value, slot) in [
        (controller.n, &mut section.n),
        (controller.m, &mut section.m),
        (controller.d, &mut section.d),
    ] {
        if let Some(value) = value {
            *slot = value;
        }
    }
    for (value, slot) in [
        (controller.kp, &mut section.kp),
        (controller.lambda, &mut section.lambda),
        (controller.rho, &mut section.forgetting),
    ] {
        if let Some(value) = value {
            *slot = value;
        }
    }
    if let Some(law) = controller.law {
        section.law = match law {
            LawArg::Eq3 => Law::Eq3,
            LawArg::Strict => Law::Strict,
        };
    }
    if let Some(history) = controller.u0_history {
        section.u0_history = match history {
            U0HistoryArg::Applied => U0History::Applied,
            U0HistoryArg::Commanded => U0History::Commanded,
        };
    }
    if let Some(learning) = controller.dead_zone_learning {
        section.dead_zone_learning = learning == OnOff::On;
    }
    if let Some(braking) = controller.braking {
        section.braking = braking == OnOff::On;
    }
    section.validate()?;
    config.motor = motor;
    config.controller = section;
    Ok(config)
}

/// "n=2 m=1 d=1 kp=5 λ=1 ρ=0.99 law=eq3 history=applied" for reports.
pub fn describe(config: &ControllerConfig) -> String {
    format!(
        "n={} m={} d={} kp={} λ={} ρ={} law={} u0-history={}{}{}{}",
        config.n,
        config.m,
        config.d,
        config.kp,
        config.lambda,
        config.forgetting,
        config.law.name(),
        config.u0_history.name(),
        if config.dead_zone_learning {
            " dead-zone-learning"
        } else {
            ""
        },
        if config.feedforward {
            ""
        } else {
            " no-feedforward"
        },
        if config.braking { " braking" } else { "" },
    )
}
