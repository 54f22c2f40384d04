//! Drive-enable, fault / e-stop and limit / home switch lines through the
//! Linux GPIO character device, where a board has them. Setting or reading a
//! line is an ioctl, so the loop never does it: a supervisor thread mirrors
//! the loop's "drive wanted" flag onto the enable line, keeps the switch
//! levels in an atomic the loop reads, and, when the fault line is asserted,
//! drops the enable line at once itself and raises a flag the loop reads as a
//! hardware fault (latched until usmd restarts).

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use gpiocdev::line::Value;
use thiserror::Error;

use super::regs::{INPUTS_HOME, INPUTS_LIMIT_NEGATIVE, INPUTS_LIMIT_POSITIVE};

/// How often the supervisor looks at the lines.
const SUPERVISE_EVERY: Duration = Duration::from_millis(1);

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum GpioError {
    #[error(
        "GPIO line '{0}' is not accepted: use CHIP:OFFSET or CHIP:NAME, e.g. gpiochip0:17, /dev/gpiochip0:17 or gpiochip0:LIMIT_N"
    )]
    Spec(String),
    #[error("cannot request GPIO line {line} (mmap.{key}): {cause}")]
    Request {
        key: &'static str,
        line: String,
        cause: String,
    },
    #[error(
        "GPIO line {line} (mmap.{key}) is not accepted: the chip has no line named {name:?}; use an offset or a name its lines have (gpioinfo lists them)"
    )]
    NoSuchName {
        key: &'static str,
        line: String,
        name: String,
    },
    #[error(
        "GPIO line {line} (mmap.{key}) is not accepted: the chip has {lines} lines; use an offset from 0 to {last}",
        last = lines.saturating_sub(1)
    )]
    NoSuchOffset {
        key: &'static str,
        line: String,
        lines: u32,
    },
    #[error("GPIO line {line} failed: {cause}")]
    Io { line: String, cause: String },
}

/// A line of a chip: by offset, or by the name the chip gives it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LineId {
    Offset(u32),
    Name(String),
}

/// A line named by chip and offset or line name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LineSpec {
    pub chip: PathBuf,
    pub line: LineId,
}

impl LineSpec {
    /// `CHIP:LINE`: the chip as `gpiochipN` or a path, the line as an
    /// offset (all digits) or a line name.
    pub fn parse(text: &str) -> Result<LineSpec, GpioError> {
        let refuse = || GpioError::Spec(text.to_string());
        let (chip, line) = text.rsplit_once(':').ok_or_else(refuse)?;
        if chip.is_empty() || line.is_empty() {
            return Err(refuse());
        }
        let line = if line.bytes().all(|b| b.is_ascii_digit()) {
            LineId::Offset(line.parse().map_err(|_| refuse())?)
        } else {
            LineId::Name(line.to_string())
        };
        let chip = if chip.starts_with('/') {
            PathBuf::from(chip)
        } else {
            PathBuf::from("/dev").join(chip)
        };
        Ok(LineSpec { chip, line })
    }
}

impl core::fmt::Display for LineSpec {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match &self.line {
            LineId::Offset(offset) => write!(f, "{}:{offset}", self.chip.display()),
            LineId::Name(name) => write!(f, "{}:{name}", self.chip.display()),
        }
    }
}

/// The configured lines; each may be absent.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct LineSpecs {
    /// Output, asserted while the drive may run.
    pub enable: Option<LineSpec>,
    /// Input, asserted = fault / emergency stop.
    pub fault: Option<LineSpec>,
    /// Inputs, asserted = the switch is pressed.
    pub limit_negative: Option<LineSpec>,
    pub limit_positive: Option<LineSpec>,
    pub home: Option<LineSpec>,
}

impl LineSpecs {
    /// The `[mmap]` keys, in the order of [`LineSpecs::by_key`].
    pub const KEYS: [&'static str; 5] = [
        "enable_line",
        "fault_line",
        "limit_negative_line",
        "limit_positive_line",
        "home_line",
    ];

    /// Each line with its `[mmap]` key.
    pub fn by_key(&self) -> [(&'static str, Option<&LineSpec>); 5] {
        let [enable, fault, negative, positive, home] = Self::KEYS;
        [
            (enable, self.enable.as_ref()),
            (fault, self.fault.as_ref()),
            (negative, self.limit_negative.as_ref()),
            (positive, self.limit_positive.as_ref()),
            (home, self.home.as_ref()),
        ]
    }

    pub fn is_empty(&self) -> bool {
        self.by_key().iter().all(|(_, spec)| spec.is_none())
    }

    /// Any limit or home switch line.
    pub fn has_switches(&self) -> bool {
        self.limit_negative.is_some() || self.limit_positive.is_some() || self.home.is_some()
    }
}

/// The lines, as the supervisor sees them.
pub trait SafetyLines: Send {
    fn set_drive_enable(&mut self, on: bool) -> Result<(), GpioError>;
    fn fault_asserted(&mut self) -> Result<bool, GpioError>;
    /// The switches pressed, as INPUTS bits (`INPUTS_*`); 0 without switch lines.
    fn switches(&mut self) -> Result<u32, GpioError> {
        Ok(0)
    }
}

/// One requested line: the request, its offset on the chip, and how it was
/// written (for errors).
struct Requested {
    request: gpiocdev::Request,
    offset: u32,
    shown: String,
}

impl Requested {
    fn is_active(&self) -> Result<bool, GpioError> {
        self.request
            .value(self.offset)
            .map(|v| v == Value::Active)
            .map_err(|e| GpioError::Io {
                line: self.shown.clone(),
                cause: e.to_string(),
            })
    }
}

/// The lines on real GPIO chips. Not exercised by the test suite (the
/// development machines have no GPIO chip); the supervisor's logic is,
/// through a fake.
pub struct GpiocdevLines {
    enable: Option<Requested>,
    fault: Option<Requested>,
    /// Negative limit, positive limit, home, with their INPUTS bits.
    switches: [(Option<Requested>, u32); 3],
}

/// The offset of `spec`'s line on its chip: a name looked up, an offset
/// checked against the chip's line count.
fn resolve(key: &'static str, spec: &LineSpec) -> Result<u32, GpioError> {
    let shown = spec.to_string();
    let request_error = |cause: String| GpioError::Request {
        key,
        line: shown.clone(),
        cause,
    };
    let chip = gpiocdev::Chip::from_path(&spec.chip).map_err(|e| request_error(e.to_string()))?;
    match &spec.line {
        LineId::Name(name) => chip
            .find_line_info(name)
            .map(|info| info.offset)
            .ok_or_else(|| GpioError::NoSuchName {
                key,
                line: shown.clone(),
                name: name.clone(),
            }),
        LineId::Offset(offset) => {
            let lines = chip
                .info()
                .map_err(|e| request_error(e.to_string()))?
                .num_lines;
            if *offset < lines {
                Ok(*offset)
            } else {
                Err(GpioError::NoSuchOffset {
                    key,
                    line: shown.clone(),
                    lines,
                })
            }
        }
    }
}

fn request(key: &'static str, spec: &LineSpec, output: bool) -> Result<Requested, GpioError> {
    let offset = resolve(key, spec)?;
    let mut builder = gpiocdev::Request::builder();
    builder
        .on_chip(&spec.chip)
        .with_consumer("usmd")
        .with_line(offset);
    if output {
        builder.as_output(Value::Inactive);
    } else {
        builder.as_input();
    }
    let request = builder.request().map_err(|e| GpioError::Request {
        key,
        line: spec.to_string(),
        cause: e.to_string(),
    })?;
    Ok(Requested {
        request,
        offset,
        shown: spec.to_string(),
    })
}

impl GpiocdevLines {
    /// Requests the enable line as an output (inactive) and the others as
    /// inputs; any may be absent.
    pub fn request(specs: &LineSpecs) -> Result<GpiocdevLines, GpioError> {
        let [enable, fault, negative, positive, home] = specs.by_key();
        let input = |(key, spec): (&'static str, Option<&LineSpec>)| {
            spec.map(|spec| request(key, spec, false)).transpose()
        };
        Ok(GpiocdevLines {
            enable: enable
                .1
                .map(|spec| request(enable.0, spec, true))
                .transpose()?,
            fault: input(fault)?,
            switches: [
                (input(negative)?, INPUTS_LIMIT_NEGATIVE),
                (input(positive)?, INPUTS_LIMIT_POSITIVE),
                (input(home)?, INPUTS_HOME),
            ],
        })
    }
}

impl SafetyLines for GpiocdevLines {
    fn set_drive_enable(&mut self, on: bool) -> Result<(), GpioError> {
        if let Some(enable) = &self.enable {
            let value = if on { Value::Active } else { Value::Inactive };
            enable
                .request
                .set_value(enable.offset, value)
                .map_err(|e| GpioError::Io {
                    line: enable.shown.clone(),
                    cause: e.to_string(),
                })?;
        }
        Ok(())
    }

    fn fault_asserted(&mut self) -> Result<bool, GpioError> {
        match &self.fault {
            Some(fault) => fault.is_active(),
            None => Ok(false),
        }
    }

    fn switches(&mut self) -> Result<u32, GpioError> {
        let mut bits = 0;
        for (line, bit) in &self.switches {
            if let Some(line) = line
                && line.is_active()?
            {
                bits |= bit;
            }
        }
        Ok(bits)
    }
}

/// The flags the supervisor shares with the loop.
#[derive(Debug, Clone, Default)]
pub struct LineFlags {
    /// Set by the loop: the drive may run (mirrored onto the enable line).
    pub drive_wanted: Arc<AtomicBool>,
    /// Set by the supervisor, latched: the fault line was asserted or a line failed.
    pub fault: Arc<AtomicBool>,
    /// Kept by the supervisor: the switches pressed, INPUTS bits.
    pub switches: Arc<AtomicU32>,
    /// Set to stop the supervisor.
    pub stop: Arc<AtomicBool>,
}

/// Starts the supervisor. A line that fails counts as a fault: the drive
/// goes off and stays off.
pub fn spawn_line_supervisor(
    mut lines: Box<dyn SafetyLines>,
    flags: LineFlags,
) -> std::io::Result<JoinHandle<Option<GpioError>>> {
    let LineFlags {
        drive_wanted,
        fault,
        switches,
        stop,
    } = flags;
    std::thread::Builder::new()
        .name("usmd-gpio".to_string())
        .spawn(move || {
            let mut first_error = None;
            while !stop.load(Ordering::Relaxed) {
                let asserted = match lines.fault_asserted() {
                    Ok(asserted) => asserted,
                    Err(error) => {
                        first_error.get_or_insert(error);
                        true
                    }
                };
                if asserted {
                    fault.store(true, Ordering::Relaxed);
                }
                match lines.switches() {
                    Ok(bits) => switches.store(bits, Ordering::Relaxed),
                    // A switch that cannot be read may be a limit not seen.
                    Err(error) => {
                        first_error.get_or_insert(error);
                        fault.store(true, Ordering::Relaxed);
                    }
                }
                let enable = drive_wanted.load(Ordering::Relaxed) && !fault.load(Ordering::Relaxed);
                if let Err(error) = lines.set_drive_enable(enable) {
                    first_error.get_or_insert(error);
                    fault.store(true, Ordering::Relaxed);
                }
                std::thread::sleep(SUPERVISE_EVERY);
            }
            let _ = lines.set_drive_enable(false);
            first_error
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    #[derive(Default)]
    struct Board {
        enable: bool,
        fault: bool,
        switches: u32,
        switches_fail: bool,
    }

    struct FakeLines(Arc<Mutex<Board>>);

    impl SafetyLines for FakeLines {
        fn set_drive_enable(&mut self, on: bool) -> Result<(), GpioError> {
            self.0.lock().unwrap().enable = on;
            Ok(())
        }
        fn fault_asserted(&mut self) -> Result<bool, GpioError> {
            Ok(self.0.lock().unwrap().fault)
        }
        fn switches(&mut self) -> Result<u32, GpioError> {
            let board = self.0.lock().unwrap();
            if board.switches_fail {
                return Err(GpioError::Io {
                    line: "/dev/gpiochip0:LIMIT_N".to_string(),
                    cause: "gone".to_string(),
                });
            }
            Ok(board.switches)
        }
    }

    fn eventually(what: &str, condition: impl Fn() -> bool) {
        let start = std::time::Instant::now();
        while !condition() {
            assert!(start.elapsed() < Duration::from_secs(10), "never: {what}");
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    fn supervise(board: &Arc<Mutex<Board>>) -> (LineFlags, JoinHandle<Option<GpioError>>) {
        let flags = LineFlags::default();
        let handle =
            spawn_line_supervisor(Box::new(FakeLines(board.clone())), flags.clone()).unwrap();
        (flags, handle)
    }

    #[test]
    fn the_enable_line_follows_the_loop_until_the_fault_line_latches_it_off() {
        let board = Arc::new(Mutex::new(Board::default()));
        let (flags, handle) = supervise(&board);
        let LineFlags {
            drive_wanted: wanted,
            fault,
            stop,
            ..
        } = flags;
        wanted.store(true, Ordering::Relaxed);
        eventually("enable follows", || board.lock().unwrap().enable);
        board.lock().unwrap().fault = true;
        eventually("fault flag", || fault.load(Ordering::Relaxed));
        eventually("enable dropped", || !board.lock().unwrap().enable);
        // Latched: the fault line going away does not re-enable the drive.
        board.lock().unwrap().fault = false;
        std::thread::sleep(Duration::from_millis(20));
        assert!(!board.lock().unwrap().enable && fault.load(Ordering::Relaxed));
        stop.store(true, Ordering::Relaxed);
        assert_eq!(handle.join().unwrap(), None);
    }

    #[test]
    fn the_switch_levels_reach_the_shared_bits() {
        let board = Arc::new(Mutex::new(Board::default()));
        let (flags, handle) = supervise(&board);
        let bits = || flags.switches.load(Ordering::Relaxed);
        board.lock().unwrap().switches = INPUTS_HOME;
        eventually("home pressed", || bits() == INPUTS_HOME);
        board.lock().unwrap().switches = INPUTS_LIMIT_NEGATIVE | INPUTS_LIMIT_POSITIVE;
        eventually("both limits", || {
            bits() == INPUTS_LIMIT_NEGATIVE | INPUTS_LIMIT_POSITIVE
        });
        board.lock().unwrap().switches = 0;
        eventually("released", || bits() == 0);
        // Levels, not latches, and no fault from a pressed switch.
        assert!(!flags.fault.load(Ordering::Relaxed));
        flags.stop.store(true, Ordering::Relaxed);
        assert_eq!(handle.join().unwrap(), None);
    }

    #[test]
    fn a_switch_line_that_fails_is_a_fault() {
        let board = Arc::new(Mutex::new(Board::default()));
        let (flags, handle) = supervise(&board);
        flags.drive_wanted.store(true, Ordering::Relaxed);
        eventually("enable follows", || board.lock().unwrap().enable);
        board.lock().unwrap().switches_fail = true;
        eventually("fault flag", || flags.fault.load(Ordering::Relaxed));
        eventually("enable dropped", || !board.lock().unwrap().enable);
        flags.stop.store(true, Ordering::Relaxed);
        let error = handle.join().unwrap().expect("the error is reported");
        assert!(error.to_string().contains("LIMIT_N"), "{error}");
    }

    #[test]
    fn line_specs_parse_or_say_what_is_accepted() {
        assert_eq!(
            LineSpec::parse("gpiochip0:17").unwrap(),
            LineSpec {
                chip: "/dev/gpiochip0".into(),
                line: LineId::Offset(17)
            }
        );
        assert_eq!(
            LineSpec::parse("/dev/gpiochip2:3").unwrap().chip,
            PathBuf::from("/dev/gpiochip2")
        );
        let named = LineSpec::parse("gpiochip0:LIMIT_N").unwrap();
        assert_eq!(named.line, LineId::Name("LIMIT_N".to_string()));
        assert_eq!(named.to_string(), "/dev/gpiochip0:LIMIT_N");
        for bad in ["gpiochip0", "gpiochip0:", ":3", "", "gpiochip0:99999999999"] {
            assert!(
                LineSpec::parse(bad)
                    .unwrap_err()
                    .to_string()
                    .contains("use CHIP:OFFSET or CHIP:NAME"),
                "{bad}"
            );
        }
    }

    #[test]
    fn a_missing_chip_is_a_one_line_error_naming_the_key() {
        for (specs, key) in [
            (
                LineSpecs {
                    enable: Some(LineSpec::parse("gpiochip-nonexistent:1").unwrap()),
                    ..LineSpecs::default()
                },
                "mmap.enable_line",
            ),
            (
                LineSpecs {
                    home: Some(LineSpec::parse("gpiochip-nonexistent:HOME").unwrap()),
                    ..LineSpecs::default()
                },
                "mmap.home_line",
            ),
        ] {
            let error = match GpiocdevLines::request(&specs) {
                Err(error) => error.to_string(),
                Ok(_) => panic!("a chip that does not exist was requested"),
            };
            assert!(
                error.contains("/dev/gpiochip-nonexistent:") && error.contains(key),
                "{error}"
            );
            assert!(!error.contains('\n'), "{error}");
        }
    }
}
