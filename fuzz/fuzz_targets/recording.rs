//! Recordings as `usmctl replay` and `recover` read them, any bytes: a
//! recording or a one-line error, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use usm_recording::Recording;

fuzz_target!(|data: &[u8]| {
    for result in [
        Recording::from_bytes(data, "fuzz.mcap"),
        Recording::from_bytes_lenient(data, "fuzz.mcap"),
    ] {
        if let Err(error) = result {
            assert!(!error.to_string().contains('\n'), "{error}");
        }
    }
});
