//! Absolute-deadline ticks on CLOCK_MONOTONIC.
//!
//! Deadlines sit on a fixed grid t0 + k·period. Overrun policy: when a tick
//! ends after the next deadline, the missed periods are skipped (never run
//! late in a burst), each one counts as an overrun, the grid stays where it
//! was, and the next tick is told how many periods passed. Reading the clock
//! is a vDSO call (no kernel entry); the only system call is the sleep.

use nix::sys::time::TimeSpec;
use nix::time::{ClockId, ClockNanosleepFlags, clock_gettime, clock_nanosleep};

use crate::loop_body::TickTiming;
use crate::runner::TickClock;

pub struct MonotonicClock {
    period_ns: u64,
    /// Deadline of the next tick; 0 before the first.
    next_deadline_ns: u64,
    tick: u64,
    overruns: u64,
}

impl MonotonicClock {
    pub fn new(period_ns: u64) -> MonotonicClock {
        MonotonicClock {
            period_ns: period_ns.max(1),
            next_deadline_ns: 0,
            tick: 0,
            overruns: 0,
        }
    }

    pub fn overruns(&self) -> u64 {
        self.overruns
    }

    pub fn now() -> u64 {
        clock_gettime(ClockId::CLOCK_MONOTONIC)
            .map(|t| t.tv_sec() as u64 * 1_000_000_000 + t.tv_nsec() as u64)
            .unwrap_or(0)
    }

    fn sleep_until(deadline_ns: u64) {
        // time_t and tv_nsec's c_long: i64 on 64-bit targets, i32 on armv7
        // (seconds since boot on CLOCK_MONOTONIC fit either way).
        let request = TimeSpec::new(
            (deadline_ns / 1_000_000_000) as nix::libc::time_t,
            (deadline_ns % 1_000_000_000) as nix::libc::c_long,
        );
        // An absolute sleep interrupted by a signal is simply resumed.
        while let Err(nix::errno::Errno::EINTR) = clock_nanosleep(
            ClockId::CLOCK_MONOTONIC,
            ClockNanosleepFlags::TIMER_ABSTIME,
            &request,
        ) {}
    }
}

impl TickClock for MonotonicClock {
    fn wait_next(&mut self) -> TickTiming {
        let mut elapsed_periods = 1u32;
        if self.next_deadline_ns == 0 {
            self.next_deadline_ns = Self::now() + self.period_ns;
            elapsed_periods = 0;
        } else {
            let now = Self::now();
            if now > self.next_deadline_ns {
                let missed = (now - self.next_deadline_ns) / self.period_ns + 1;
                self.overruns += missed;
                self.tick += missed;
                self.next_deadline_ns += missed * self.period_ns;
                elapsed_periods = u32::try_from(missed + 1).unwrap_or(u32::MAX);
            }
            self.tick += 1;
        }
        let deadline = self.next_deadline_ns;
        Self::sleep_until(deadline);
        let woke = Self::now();
        self.next_deadline_ns = deadline + self.period_ns;
        TickTiming {
            tick: self.tick,
            timestamp_ns: deadline,
            elapsed_periods,
            wakeup_latency_ns: u32::try_from(woke.saturating_sub(deadline)).unwrap_or(u32::MAX),
            overruns: self.overruns,
        }
    }

    fn now_ns(&self) -> u64 {
        Self::now()
    }
}
