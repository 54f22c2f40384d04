//! Drive-enable and fault / e-stop lines through the Linux GPIO character
//! device, where a board has them. Setting or reading a line is an ioctl, so
//! the loop never does it: a supervisor thread mirrors the loop's "drive
//! wanted" flag onto the enable line and, when the fault line is asserted,
//! drops the enable line at once itself and raises a flag the loop reads as a
//! hardware fault (latched until usmd restarts).

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use gpiocdev::line::Value;
use thiserror::Error;

/// How often the supervisor looks at the lines.
const SUPERVISE_EVERY: Duration = Duration::from_millis(1);

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum GpioError {
    #[error(
        "GPIO line '{0}' is not accepted: use CHIP:OFFSET, e.g. gpiochip0:17 or /dev/gpiochip0:17"
    )]
    Spec(String),
    #[error("cannot request GPIO line {line}: {cause}")]
    Request { line: String, cause: String },
    #[error("GPIO line {line} failed: {cause}")]
    Io { line: String, cause: String },
}

/// A line named by chip and offset.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LineSpec {
    pub chip: PathBuf,
    pub offset: u32,
}

impl LineSpec {
    pub fn parse(text: &str) -> Result<LineSpec, GpioError> {
        let (chip, offset) = text
            .rsplit_once(':')
            .ok_or_else(|| GpioError::Spec(text.to_string()))?;
        let offset: u32 = offset
            .parse()
            .map_err(|_| GpioError::Spec(text.to_string()))?;
        if chip.is_empty() {
            return Err(GpioError::Spec(text.to_string()));
        }
        let chip = if chip.starts_with('/') {
            PathBuf::from(chip)
        } else {
            PathBuf::from("/dev").join(chip)
        };
        Ok(LineSpec { chip, offset })
    }
}

impl core::fmt::Display for LineSpec {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{}:{}", self.chip.display(), self.offset)
    }
}

/// The two lines, as the supervisor sees them.
pub trait SafetyLines: Send {
    fn set_drive_enable(&mut self, on: bool) -> Result<(), GpioError>;
    fn fault_asserted(&mut self) -> Result<bool, GpioError>;
}

/// The lines on real GPIO chips. Not exercised by the test suite (the
/// development machines have no GPIO chip); the supervisor's logic is,
/// through a fake.
pub struct GpiocdevLines {
    enable: Option<(gpiocdev::Request, LineSpec)>,
    fault: Option<(gpiocdev::Request, LineSpec)>,
}

impl GpiocdevLines {
    /// Requests the enable line as an output (inactive) and the fault line
    /// as an input; either may be absent.
    pub fn request(
        enable: Option<&LineSpec>,
        fault: Option<&LineSpec>,
    ) -> Result<GpiocdevLines, GpioError> {
        let request = |spec: &LineSpec, output: bool| -> Result<gpiocdev::Request, GpioError> {
            let mut builder = gpiocdev::Request::builder();
            builder
                .on_chip(&spec.chip)
                .with_consumer("usmd")
                .with_line(spec.offset);
            if output {
                builder.as_output(Value::Inactive);
            } else {
                builder.as_input();
            }
            builder.request().map_err(|e| GpioError::Request {
                line: spec.to_string(),
                cause: e.to_string(),
            })
        };
        Ok(GpiocdevLines {
            enable: enable
                .map(|spec| request(spec, true).map(|r| (r, spec.clone())))
                .transpose()?,
            fault: fault
                .map(|spec| request(spec, false).map(|r| (r, spec.clone())))
                .transpose()?,
        })
    }
}

impl SafetyLines for GpiocdevLines {
    fn set_drive_enable(&mut self, on: bool) -> Result<(), GpioError> {
        if let Some((request, spec)) = &self.enable {
            let value = if on { Value::Active } else { Value::Inactive };
            request
                .set_value(spec.offset, value)
                .map_err(|e| GpioError::Io {
                    line: spec.to_string(),
                    cause: e.to_string(),
                })?;
        }
        Ok(())
    }

    fn fault_asserted(&mut self) -> Result<bool, GpioError> {
        match &self.fault {
            Some((request, spec)) => request
                .value(spec.offset)
                .map(|v| v == Value::Active)
                .map_err(|e| GpioError::Io {
                    line: spec.to_string(),
                    cause: e.to_string(),
                }),
            None => Ok(false),
        }
    }
}

/// Starts the supervisor. A line that fails counts as a fault: the drive
/// goes off and stays off.
pub fn spawn_line_supervisor(
    mut lines: Box<dyn SafetyLines>,
    drive_wanted: Arc<AtomicBool>,
    fault: Arc<AtomicBool>,
    stop: Arc<AtomicBool>,
) -> std::io::Result<JoinHandle<Option<GpioError>>> {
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
    }

    fn eventually(what: &str, condition: impl Fn() -> bool) {
        let start = std::time::Instant::now();
        while !condition() {
            assert!(start.elapsed() < Duration::from_secs(10), "never: {what}");
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    #[test]
    fn the_enable_line_follows_the_loop_until_the_fault_line_latches_it_off() {
        let board = Arc::new(Mutex::new(Board::default()));
        let (wanted, fault, stop) = (
            Arc::new(AtomicBool::new(false)),
            Arc::new(AtomicBool::new(false)),
            Arc::new(AtomicBool::new(false)),
        );
        let handle = spawn_line_supervisor(
            Box::new(FakeLines(board.clone())),
            wanted.clone(),
            fault.clone(),
            stop.clone(),
        )
        .unwrap();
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
    fn line_specs_parse_or_say_what_is_accepted() {
        assert_eq!(
            LineSpec::parse("gpiochip0:17").unwrap(),
            LineSpec {
                chip: "/dev/gpiochip0".into(),
                offset: 17
            }
        );
        assert_eq!(
            LineSpec::parse("/dev/gpiochip2:3").unwrap().chip,
            PathBuf::from("/dev/gpiochip2")
        );
        for bad in ["gpiochip0", "gpiochip0:x", ":3", ""] {
            assert!(
                LineSpec::parse(bad)
                    .unwrap_err()
                    .to_string()
                    .contains("use CHIP:OFFSET"),
                "{bad}"
            );
        }
    }

    #[test]
    fn a_missing_chip_is_a_one_line_error() {
        let spec = LineSpec::parse("gpiochip-nonexistent:1").unwrap();
        let error = match GpiocdevLines::request(Some(&spec), None) {
            Err(error) => error.to_string(),
            Ok(_) => panic!("a chip that does not exist was requested"),
        };
        assert!(
            error.contains("/dev/gpiochip-nonexistent:1") && !error.contains('\n'),
            "{error}"
        );
    }
}
