//! The daemon's TOML configuration: any text is a checked configuration or
//! a one-line error, never a panic; an accepted one builds its controller.
#![no_main]

use libfuzzer_sys::fuzz_target;
use usmd::config::Config;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match Config::parse(text, "fuzz.toml") {
        Ok(config) => {
            assert!(usm_control::SelfTuningController::new(config.controller).is_ok());
            let _ = Config::from_json(&config.to_json());
        }
        Err(error) => assert!(!error.to_string().contains('\n'), "{error}"),
    }
});
