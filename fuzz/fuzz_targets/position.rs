//! The position parser of `usmctl setpoint` ("36deg", "0.1rev", …) and its
//! conversion to counts: any text gets a value or an error, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use usm_shm_schema::position::Position;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(position) = Position::parse(text) {
        for counts_per_rev in [4, 10_000, u32::MAX] {
            if let Ok(counts) = position.to_counts(counts_per_rev) {
                assert!(counts.abs() <= usm_shm_schema::position::POSITION_LIMIT_COUNTS);
            }
        }
    }
});
