//! `usmd`: runs the real-time position loop of one motor axis, or the same
//! loop offline (`simulate`, `reproduce`).

mod cli;
mod family;
mod family_out;
mod figures;
mod flags;
mod logging;
#[cfg(test)]
mod manpages;
mod reproduce;
mod selfcheck;
mod serve;
mod simulate;
mod supervision;

use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = match cli::parse() {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    match cli.command {
        None => {
            logging::init_logging();
            // iceoryx2's own warnings are multi-line dumps (e.g. for every
            // connection attempt of another user); usmd says what matters
            // in its own words.
            iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Error);
            match serve::run(cli.run) {
                Ok(()) => ExitCode::SUCCESS,
                Err(error) => {
                    tracing::error!("{}", usm_shm_schema::cli::error_line(error.as_ref()));
                    ExitCode::FAILURE
                }
            }
        }
        Some(command) => {
            usm_shm_schema::closed_pipe::end_quietly_on_closed_pipe();
            let result = match command {
                cli::Command::Simulate(args) => simulate::run(*args),
                cli::Command::Reproduce(args) => reproduce::run(args),
            };
            match result {
                Ok(()) => ExitCode::SUCCESS,
                Err(error) => {
                    eprintln!("usmd: {}", usm_shm_schema::cli::error_line(error.as_ref()));
                    ExitCode::FAILURE
                }
            }
        }
    }
}
