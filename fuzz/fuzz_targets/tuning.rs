//! `usmctl set` text as it arrives over IPC, any bytes: the daemon refuses
//! it in words or takes it, and what it takes passes the config file's
//! own checks.
#![no_main]

use libfuzzer_sys::fuzz_target;
use usmd::config::Config;
use usmd::tuning::Tuning;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let tuning = Tuning::from_config(&Config::default());
    match tuning.apply(&text) {
        Ok(tuned) => {
            assert!(tuned.controller.validate().is_ok());
            assert!(tuned.motion.validate().is_ok());
        }
        Err(error) => assert!(!error.to_string().is_empty()),
    }
});
