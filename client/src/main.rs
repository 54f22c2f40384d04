//! `usmctl`: the operator's command line for `usmd`.

mod cmd;
#[cfg(test)]
mod generated;
#[cfg(test)]
mod hyphen_values;

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use usm_client::remote::{Remote, RemoteTarget};
use usm_shm_schema::InstanceName;
use usm_shm_schema::services::{DEFAULT_INSTANCE, INSTANCE_ENV};

#[derive(Debug, Parser)]
#[command(
    name = "usmctl",
    version,
    about = "Operate a usmd position loop: move, inspect, watch"
)]
struct Cli {
    /// Instance (axis) to talk to.
    #[arg(long, global = true, env = INSTANCE_ENV, default_value = DEFAULT_INSTANCE, value_name = "NAME")]
    instance: String,

    /// Reach the axes through a usm-gateway (tcp/HOST:PORT, docs/remote.md)
    /// instead of this host's shared memory.
    #[arg(long, global = true, env = "USM_CONNECT", value_name = "ENDPOINT")]
    connect: Option<String>,

    /// A zenoh configuration (json5) for the remote connection: endpoints,
    /// TLS, user and password (--connect replaces its endpoints).
    #[arg(long, global = true, env = "USM_ZENOH_CONFIG", value_name = "FILE")]
    zenoh_config: Option<std::path::PathBuf>,

    /// The host of the instance, when several reachable hosts have one of
    /// that name (remote only).
    #[arg(long, global = true, value_name = "NAME", value_parser = usm_client::remote::keys::parse_host)]
    host: Option<String>,

    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// The axes there are: this host's, or (--connect) every reachable host's.
    List,
    /// Step to a position (36deg, 0.1rev, 1000counts, …): the paper's unprofiled setpoint.
    Setpoint(cmd::setpoint::Args),
    /// Profiled move with velocity, acceleration and jerk limits (S-curve or trapezoid).
    Move(cmd::r#move::Args),
    /// Slow to rest within the [motion] limits, then hold (the drive stays on).
    Stop,
    /// Find the reference mark (index, home or limit switch) and set the position from it.
    Home(cmd::home::Args),
    /// Follow the loop's wave generator: a sine or triangle about a centre.
    Track(cmd::track::Args),
    /// Change gains, the law or the motion defaults while the axis runs.
    Set(cmd::set::Args),
    /// The values in force of what `set` may change.
    Get(cmd::get::Args),
    /// Print the newest state once.
    Status(cmd::status::Args),
    /// Live view of the axis; Ctrl-C to leave.
    Watch(cmd::watch::Args),
    /// Loop timing: wake-up latency and execution-time percentiles, histogram.
    Stats(cmd::stats::Args),
    /// Real-time self-check: kernel, scheduling, memory lock, CPU, cgroup.
    Doctor(cmd::doctor::Args),
    /// Drive on: closed-loop control holding the present position.
    Enable,
    /// Drive off, phase 0.
    Disable,
    /// Leave a latched fault (its cause is shown first); the drive stays off.
    Reset,
    /// Changes of mode and fault, with their reasons (the last 16; --follow for new ones).
    Events(cmd::events::Args),
    /// Serve the live view to Foxglove (WebSocket): states, events, stats, doctor.
    Foxglove(cmd::foxglove::Args),
    /// Record the daemon's state, snapshots and commands to MCAP.
    Record(cmd::record::Args),
    /// Publish a recording at its pace, or re-execute it (--verify).
    Replay(cmd::replay::Args),
    /// Draw a recording: position, phase, θ, tick timing.
    Plot(cmd::plot::Args),
    /// Rewrite the readable part of an unfinished recording.
    Recover(cmd::recover::Args),
    /// Print a shell completion script (bash, zsh, fish, …).
    Completions(cmd::completions::Args),
}

fn main() -> ExitCode {
    // What the process leaves behind when a closed pipe ends it is cleaned
    // by the next client, as after any crash.
    usm_shm_schema::closed_pipe::end_quietly_on_closed_pipe();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(error) if error.use_stderr() => {
            eprintln!(
                "usmctl: {}",
                usm_shm_schema::cli::one_line_error(&error.render().to_string())
            );
            return ExitCode::from(2);
        }
        Err(error) => {
            let _ = error.print();
            return ExitCode::SUCCESS;
        }
    };
    // Needs no daemon: shells may run it at every start.
    if let Command::Completions(args) = &cli.command {
        return cmd::completions::run(args).unwrap_or_else(|error| {
            eprintln!(
                "usmctl: {}",
                usm_shm_schema::cli::error_line(error.as_ref())
            );
            ExitCode::FAILURE
        });
    }
    // iceoryx2 would otherwise print its own warnings for expected cases
    // such as "no such service"; usmctl says those in its own words.
    iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Fatal);
    let instance = match InstanceName::new(&cli.instance) {
        Ok(instance) => instance,
        Err(error) => {
            eprintln!("usmctl: {error}");
            return ExitCode::from(2);
        }
    };
    if cli.remote() && !cli.command.works_remotely() {
        eprintln!(
            "usmctl: {} does not work over --connect yet: run it on the axis's own host (remote: {})",
            cli.command.name(),
            cmd::REMOTE_COMMANDS
        );
        return ExitCode::from(2);
    }
    let target = match target(instance, &cli) {
        Ok(target) => target,
        Err(error) => {
            eprintln!(
                "usmctl: {}",
                usm_shm_schema::cli::error_line(error.as_ref())
            );
            return ExitCode::FAILURE;
        }
    };
    let instance = &target.instance;
    let result = match cli.command {
        Command::List => cmd::list::run(&target),
        Command::Setpoint(args) => cmd::setpoint::run(&target, args),
        Command::Move(args) => cmd::r#move::run(&target, args),
        Command::Stop => cmd::stop::run(&target),
        Command::Home(args) => cmd::home::run(instance, args),
        Command::Track(args) => cmd::track::run(instance, args),
        Command::Set(args) => cmd::set::run(instance, args),
        Command::Get(args) => cmd::get::run(instance, args),
        Command::Status(args) => cmd::status::run(&target, args),
        Command::Watch(args) => cmd::watch::run(&target, args),
        Command::Stats(args) => cmd::stats::run(&target, args),
        Command::Doctor(args) => cmd::doctor::run(instance, args),
        Command::Enable => cmd::enable::run(&target),
        Command::Disable => cmd::disable::run(&target),
        Command::Reset => cmd::reset::run(&target),
        Command::Events(args) => cmd::events::run(&target, args),
        Command::Foxglove(args) => cmd::foxglove::run(instance, args),
        Command::Record(args) => cmd::record::run(&target, args),
        Command::Replay(args) => cmd::replay::run(instance, args),
        Command::Plot(args) => cmd::plot::run(args),
        Command::Recover(args) => cmd::recover::run(args),
        Command::Completions(args) => cmd::completions::run(&args),
    };
    match result {
        Ok(code) => code,
        Err(error) => {
            eprintln!(
                "usmctl: {}",
                usm_shm_schema::cli::error_line(error.as_ref())
            );
            ExitCode::FAILURE
        }
    }
}

/// The axis to talk to; connects to the gateways first with --connect or
/// --zenoh-config (a gateway that does not answer fails here).
fn target(instance: InstanceName, cli: &Cli) -> anyhow::Result<cmd::Target> {
    let remote = if cli.remote() {
        let target = RemoteTarget {
            endpoint: cli.connect.clone(),
            config_file: cli.zenoh_config.clone(),
        };
        Some(Remote::connect(&target)?)
    } else {
        if cli.host.is_some() {
            anyhow::bail!(
                "--host names the host of a remote instance: use it with --connect tcp/HOST:PORT"
            );
        }
        None
    };
    Ok(cmd::Target {
        instance,
        remote,
        host: cli.host.clone(),
    })
}

impl Cli {
    /// Whether the axis is reached through a gateway. Not for plot and
    /// recover, which read files alone: USM_CONNECT in the environment
    /// leaves them be.
    fn remote(&self) -> bool {
        (self.connect.is_some() || self.zenoh_config.is_some()) && !self.command.reads_files_only()
    }
}

impl Command {
    /// Whether it works through a gateway (cmd::REMOTE_COMMANDS).
    fn works_remotely(&self) -> bool {
        matches!(
            self,
            Command::List
                | Command::Status(_)
                | Command::Watch(_)
                | Command::Events(_)
                | Command::Stats(_)
                | Command::Setpoint(_)
                | Command::Move(_)
                | Command::Stop
                | Command::Record(_)
                | Command::Enable
                | Command::Disable
                | Command::Reset
        )
    }

    /// Whether it reads files alone and needs no axis.
    fn reads_files_only(&self) -> bool {
        matches!(self, Command::Plot(_) | Command::Recover(_))
    }

    /// Its name on the command line.
    fn name(&self) -> String {
        let debug = format!("{self:?}");
        let variant = debug.split(['(', ' ']).next().unwrap_or_default();
        variant.to_lowercase()
    }
}
