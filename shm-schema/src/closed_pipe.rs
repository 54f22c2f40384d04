//! Command-line tools whose output is piped (`usmctl stats | head`,
//! `usmd simulate | head -1`) end quietly when the reader goes away, as
//! other Unix tools do, instead of panicking in `println!` on EPIPE.
//! Not for the daemon's own loop: a closed log pipe must never kill it.

/// Restores the default action of SIGPIPE (Rust starts with it ignored).
/// Call first in `main`, before any thread exists.
pub fn end_quietly_on_closed_pipe() {
    // SAFETY: called before other threads exist; SIG_DFL installs no
    // handler code. The only failure (an invalid signal) cannot happen.
    unsafe {
        let _ = nix::sys::signal::signal(
            nix::sys::signal::Signal::SIGPIPE,
            nix::sys::signal::SigHandler::SigDfl,
        );
    }
}
