//! The daemon's TOML configuration. Every key has a default, unknown keys are
//! refused, and each value is checked, so a typo is a one-line error at start
//! rather than a motor that behaves differently from what was written.

use std::path::{Path, PathBuf};

use serde::Deserialize;
use thiserror::Error;

use crate::backend::MmapConfig;
use crate::backend::fpga::{GpioError, LineSpec, LineSpecs};
use crate::homing::{HomingConfig, HomingConfigError};
use crate::motion_config::{MotionConfig, MotionConfigError};
use crate::rt::{RtOptions, RtSetupError};
use crate::supervisor::{SupervisorConfig, SupervisorConfigError};
use usm_control::ControllerConfig;
use usm_control::motor::{MotorParams, MotorParamsError};

/// 1.024 ms, the paper's sample period.
pub const DEFAULT_PERIOD_NS: u64 = 1_024_000;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum BackendKind {
    /// The simulated motor of `motor/`.
    #[default]
    Sim,
    /// The FPGA encoder/drive block, memory-mapped (`[mmap]`).
    Mmap,
}

impl BackendKind {
    pub fn name(self) -> &'static str {
        match self {
            BackendKind::Sim => "sim",
            BackendKind::Mmap => "mmap",
        }
    }
}

/// The FPGA register block and its optional GPIO safety lines.
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct MmapSection {
    /// /dev/uioN, /dev/mem (with `address`) or a register file.
    pub device: Option<PathBuf>,
    /// Physical address of the block, for /dev/mem.
    pub address: Option<u64>,
    /// Encoder counts per revolution (×4 quadrature).
    pub counts_per_rev: u32,
    /// The core turns the drive off when the loop has not kicked it for this long.
    pub watchdog_timeout_us: u32,
    pub drive_frequency_hz: u32,
    /// GPIO output asserted while the drive may run, as CHIP:OFFSET or CHIP:NAME.
    pub enable_line: Option<String>,
    /// GPIO input that, asserted, means fault / emergency stop, as CHIP:OFFSET or CHIP:NAME.
    pub fault_line: Option<String>,
    /// GPIO input asserted while the negative limit switch is pressed.
    pub limit_negative_line: Option<String>,
    /// GPIO input asserted while the positive limit switch is pressed.
    pub limit_positive_line: Option<String>,
    /// GPIO input asserted while the home switch is pressed.
    pub home_line: Option<String>,
}

impl Default for MmapSection {
    fn default() -> Self {
        MmapSection {
            device: None,
            address: None,
            counts_per_rev: usm_shm_schema::DEFAULT_COUNTS_PER_REV,
            watchdog_timeout_us: crate::backend::fpga::regs::DEFAULT_WATCHDOG_TIMEOUT_US,
            drive_frequency_hz: crate::backend::fpga::regs::DEFAULT_DRIVE_FREQUENCY_HZ,
            enable_line: None,
            fault_line: None,
            limit_negative_line: None,
            limit_positive_line: None,
            home_line: None,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    pub backend: BackendKind,
    /// Closed-loop control from the first tick. Default: true on the
    /// simulated motor, false on hardware (`usmctl enable` turns it on).
    pub start_enabled: Option<bool>,
    #[serde(rename = "loop")]
    pub loop_: LoopSection,
    /// Parsed straight into the validated type: a value outside what is
    /// accepted is a parse error naming the file and line.
    pub controller: ControllerConfig,
    pub motor: MotorParams,
    pub mmap: MmapSection,
    pub supervisor: SupervisorConfig,
    pub motion: MotionConfig,
    pub homing: HomingConfig,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            backend: BackendKind::Sim,
            start_enabled: None,
            loop_: LoopSection::default(),
            controller: ControllerConfig::default(),
            motor: MotorParams::default(),
            mmap: MmapSection::default(),
            supervisor: SupervisorConfig::default(),
            motion: MotionConfig::default(),
            homing: HomingConfig::default(),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct LoopSection {
    /// Control period, nanoseconds (1 024 000 = 1.024 ms).
    pub period_ns: u64,
    /// SCHED_FIFO priority of the loop thread, 1–99.
    pub priority: u8,
    /// CPU to pin the loop thread to; none by default.
    pub cpu: Option<usize>,
    /// Refuse to start without SCHED_FIFO and locked memory.
    pub require_rt: bool,
    /// Wake-up latency asked of the CPUs' idle states through
    /// /dev/cpu_dma_latency while the daemon runs, µs (0 = stay out of deep
    /// C-states, as cyclictest does). Remove the key to leave idle states alone.
    pub cpu_dma_latency_us: Option<u32>,
}

impl Default for LoopSection {
    fn default() -> Self {
        let rt = RtOptions::default();
        LoopSection {
            period_ns: DEFAULT_PERIOD_NS,
            priority: rt.priority,
            cpu: rt.cpu,
            require_rt: rt.require_rt,
            cpu_dma_latency_us: Some(0),
        }
    }
}

/// A configuration file that cannot be used: the words name the file.
#[derive(Debug, Error)]
pub enum ConfigError {
    #[error("cannot read config file {path}: {cause}")]
    Read {
        path: String,
        #[source]
        cause: std::io::Error,
    },
    #[error("config file {path}, line {line}: {message}")]
    Parse {
        path: String,
        line: usize,
        message: String,
    },
    #[error("config file {path}: {cause}")]
    Invalid {
        path: String,
        #[source]
        cause: ConfigValueError,
    },
}

/// A value that is not accepted, with what is.
#[derive(Debug, Error)]
pub enum ConfigValueError {
    #[error("loop.period_ns = {0} is not accepted: use 100000 to 100000000 (0.1 ms to 100 ms)")]
    Period(u64),
    #[error(transparent)]
    Motor(#[from] MotorParamsError),
    #[error(transparent)]
    RealTime(#[from] RtSetupError),
    #[error(transparent)]
    Supervisor(#[from] SupervisorConfigError),
    #[error(transparent)]
    Motion(#[from] MotionConfigError),
    #[error(transparent)]
    Homing(#[from] HomingConfigError),
    #[error("backend = \"mmap\" needs the FPGA device: set [mmap] device or give --device PATH")]
    NoDevice,
    #[error("mmap.{key} = {value} is not accepted: use {accepted}")]
    Mmap {
        key: &'static str,
        value: u64,
        accepted: &'static str,
    },
    #[error("mmap.{key}: {cause}")]
    Line { key: &'static str, cause: GpioError },
}

impl Config {
    /// Reads and checks a config file.
    pub fn load(path: &Path) -> Result<Config, ConfigError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|cause| ConfigError::Read {
            path: shown.clone(),
            cause,
        })?;
        Config::parse(&text, &shown)
    }

    /// Parses and checks config text; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Config, ConfigError> {
        Config::parse_unchecked(text, origin)?
            .validate()
            .map_err(|cause| ConfigError::Invalid {
                path: origin.to_string(),
                cause,
            })
    }

    /// Parses config text; the sections' own types check their values.
    fn parse_unchecked(text: &str, origin: &str) -> Result<Config, ConfigError> {
        let config: Config = toml::from_str(text).map_err(|error| {
            let line = error.span().map_or(1, |span| {
                text[..span.start.min(text.len())].lines().count().max(1)
            });
            ConfigError::Parse {
                path: origin.to_string(),
                line,
                // toml's messages can span lines; an operator gets one.
                message: error.message().replace('\n', " ").trim().to_string(),
            }
        })?;
        Ok(config)
    }

    /// Checks what the sections' types do not check themselves; gives the
    /// configuration back, valid.
    pub fn validate(self) -> Result<Config, ConfigValueError> {
        if !(100_000..=100_000_000).contains(&self.loop_.period_ns) {
            return Err(ConfigValueError::Period(self.loop_.period_ns));
        }
        self.motor.validate()?;
        self.rt_options().validate()?;
        self.supervisor.validate()?;
        self.motion.validate()?;
        self.homing.validate()?;
        let mmap = &self.mmap;
        for (key, value, range, accepted) in [
            (
                "watchdog_timeout_us",
                mmap.watchdog_timeout_us,
                1_000..=1_000_000,
                "1000 to 1000000 (1 ms to 1 s)",
            ),
            (
                "drive_frequency_hz",
                mmap.drive_frequency_hz,
                1_000..=200_000,
                "1000 to 200000 Hz",
            ),
            (
                "counts_per_rev",
                mmap.counts_per_rev,
                4..=u32::MAX,
                "4 or more",
            ),
        ] {
            if !range.contains(&value) {
                return Err(ConfigValueError::Mmap {
                    key,
                    value: value.into(),
                    accepted,
                });
            }
        }
        self.safety_lines()?;
        if self.backend == BackendKind::Mmap && mmap.device.is_none() {
            return Err(ConfigValueError::NoDevice);
        }
        Ok(self)
    }

    /// Whether absolute targets wait for homing: by default on hardware.
    pub fn homing_required(&self) -> bool {
        self.homing
            .required
            .unwrap_or(self.backend == BackendKind::Mmap)
    }

    /// Whether the loop starts in closed loop.
    pub fn starts_enabled(&self) -> bool {
        self.start_enabled
            .unwrap_or(self.backend == BackendKind::Sim)
    }

    /// The mmap backend's settings (checked by `validate`).
    pub fn mmap_config(&self) -> Result<MmapConfig, ConfigValueError> {
        Ok(MmapConfig {
            device: self.mmap.device.clone().ok_or(ConfigValueError::NoDevice)?,
            address: self.mmap.address,
            counts_per_rev: self.mmap.counts_per_rev,
            watchdog_timeout_us: self.mmap.watchdog_timeout_us,
            drive_frequency_hz: self.mmap.drive_frequency_hz,
        })
    }

    /// The GPIO lines (enable, fault, switches), if any is configured.
    pub fn safety_lines(&self) -> Result<Option<LineSpecs>, ConfigValueError> {
        let parse = |key: &'static str, text: &Option<String>| {
            text.as_deref()
                .map(LineSpec::parse)
                .transpose()
                .map_err(|cause| ConfigValueError::Line { key, cause })
        };
        let mmap = &self.mmap;
        let specs = LineSpecs {
            enable: parse("enable_line", &mmap.enable_line)?,
            fault: parse("fault_line", &mmap.fault_line)?,
            limit_negative: parse("limit_negative_line", &mmap.limit_negative_line)?,
            limit_positive: parse("limit_positive_line", &mmap.limit_positive_line)?,
            home: parse("home_line", &mmap.home_line)?,
        };
        Ok((!specs.is_empty()).then_some(specs))
    }

    /// The configuration as JSON (for the info service and recordings).
    pub fn to_json(&self) -> String {
        // Plain data with string keys: serialising cannot fail.
        serde_json::to_string(self).unwrap_or_default()
    }

    /// Parses what [`Config::to_json`] wrote, and checks it.
    pub fn from_json(text: &str) -> Result<Config, ConfigError> {
        let origin = "recorded configuration";
        let config: Config = serde_json::from_str(text).map_err(|error| ConfigError::Parse {
            path: origin.to_string(),
            line: error.line(),
            message: error.to_string(),
        })?;
        config.validate().map_err(|cause| ConfigError::Invalid {
            path: origin.to_string(),
            cause,
        })
    }

    pub fn rt_options(&self) -> RtOptions {
        RtOptions {
            priority: self.loop_.priority,
            cpu: self.loop_.cpu,
            require_rt: self.loop_.require_rt,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_file_gives_the_defaults() {
        let config = Config::parse("", "test").unwrap();
        assert_eq!(config, Config::default());
        assert_eq!(config.controller.kp, 5.0);
        assert_eq!(config.loop_.priority, 80);
    }

    /// The shipped example lists every key with its default; keep them in step.
    #[test]
    fn example_config_is_the_defaults() {
        let text = include_str!("../../systemd/usmd.example.toml");
        assert_eq!(
            Config::parse(text, "usmd.example.toml").unwrap(),
            Config::default()
        );
    }

    #[test]
    fn json_round_trips() {
        let config =
            Config::parse("[controller]\nn = 3\n[motor]\nthermal_drift = true\n", "t").unwrap();
        assert_eq!(Config::from_json(&config.to_json()).unwrap(), config);
        assert!(
            Config::from_json("{\"controller\": {\"n\": 9}}")
                .unwrap_err()
                .to_string()
                .contains("n = 9")
        );
    }

    #[test]
    fn marks_and_switch_lines_parse_and_round_trip() {
        let config = Config::parse(
            "[motor]\nindex_at = 1234\nlimits = [-5000, 5000]\nhome_switch = -20\nbounce_ms = 2.5\n\
             [mmap]\nlimit_negative_line = \"gpiochip0:LIMIT_N\"\nhome_line = \"/dev/gpiochip1:7\"\n",
            "t",
        )
        .unwrap();
        assert_eq!(config.motor.index_at, Some(1234));
        assert_eq!(config.motor.limits, Some([-5000, 5000]));
        assert_eq!(config.motor.home_switch, Some(-20));
        assert_eq!(Config::from_json(&config.to_json()).unwrap(), config);
        let lines = config.safety_lines().unwrap().unwrap();
        assert!(lines.has_switches() && lines.enable.is_none() && lines.limit_positive.is_none());
        assert_eq!(lines.home.unwrap().to_string(), "/dev/gpiochip1:7");
        for (text, words) in [
            (
                "[mmap]\nhome_line = \"gpiochip0\"\n",
                "mmap.home_line: GPIO line 'gpiochip0' is not accepted: use CHIP:OFFSET or CHIP:NAME",
            ),
            (
                "[motor]\nlimits = [10, -10]\n",
                "motor.limits = [10, -10] is not accepted: use [NEG, POS] with NEG < POS",
            ),
            ("[motor]\nlimits = [1]\n", "line 2"),
        ] {
            let error = Config::parse(text, "t").unwrap_err();
            let error = usm_shm_schema::cli::error_line(&error);
            assert!(error.contains(words) && !error.contains('\n'), "{error}");
        }
    }

    #[test]
    fn keys_override_defaults() {
        let config = Config::parse(
            "start_enabled = false\n[loop]\npriority = 50\ncpu = 1\n[controller]\nn = 3\nlaw = \"strict\"\n[motor]\ndead_zone_deg = 4.0\n",
            "test",
        )
        .unwrap();
        assert!(!config.starts_enabled());
        assert_eq!(config.loop_.cpu, Some(1));
        assert_eq!(config.controller.n, 3);
        assert_eq!(config.controller.law, usm_control::Law::Strict);
        assert_eq!(config.motor.dead_zone_deg, 4.0);
    }

    #[test]
    fn bad_files_give_one_line_errors_with_what_is_accepted() {
        for (text, expected) in [
            (
                "[controller]\nkp = -1.0\n",
                "in [controller]: kp = -1 is not accepted: use a finite number > 0",
            ),
            ("[controller]\nn = 9\n", "n = 9 is not accepted: use 1 to 4"),
            ("[controller]\nlaw = \"fuzzy\"\n", "line 2"),
            ("[controler]\nkp = 1\n", "unknown field `controler`"),
            (
                "[loop]\npriority = 0\n",
                "priority 0 is not accepted: use 1 to 99",
            ),
            ("[loop]\npriority = 300\n", "line 2"),
            ("[loop]\nperiod_ns = 5\n", "period_ns = 5"),
            ("[motor]\nlag_ms = 0.0\n", "motor.lag_ms = 0"),
            (
                "backend = \"fpga\"\n",
                "unknown variant `fpga`, expected `sim`",
            ),
            ("kp = = 3", "line 1"),
        ] {
            let error = Config::parse(text, "usmd.toml")
                .expect_err(text)
                .to_string();
            assert!(error.contains(expected), "{text:?}: {error}");
            assert!(
                !error.contains('\n'),
                "{text:?}: more than one line: {error}"
            );
        }
    }
}
