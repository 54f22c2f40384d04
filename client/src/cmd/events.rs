//! `usmctl events [--json] [--follow]`: the supervisor's changes of mode and
//! fault, the last 16 kept by the daemon, then (with --follow) new ones as
//! they come.

use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::time::Duration;

use anyhow::Result;
use usm_shm_schema::events::EVENT_HISTORY;
use usm_shm_schema::{InstanceName, ModeEvent};

use usm_client::connection::{Connection, POLL_INTERVAL};

/// How long to wait for the kept events to arrive.
const HISTORY_WAIT: Duration = Duration::from_millis(200);

#[derive(Debug, clap::Args)]
pub struct Args {
    /// One JSON object per line instead of text.
    #[arg(long)]
    json: bool,
    /// Keep printing new events until Ctrl-C.
    #[arg(long)]
    follow: bool,
}

pub fn run(instance: &InstanceName, args: Args) -> Result<ExitCode> {
    let connection = Connection::open(instance)?;
    let subscriber =
        connection.subscriber::<ModeEvent>(&instance.services().events, EVENT_HISTORY)?;
    let stop = super::stop_flag()?;
    let started = std::time::Instant::now();
    let mut printed = 0;
    while !stop.load(Ordering::Relaxed) {
        while let Ok(Some(event)) = subscriber.receive() {
            print_event(event.payload(), args.json);
            printed += 1;
        }
        if !args.follow && started.elapsed() >= HISTORY_WAIT {
            break;
        }
        std::thread::sleep(POLL_INTERVAL);
    }
    if printed == 0 && !args.json {
        println!("instance {instance}: no changes of mode since the daemon started");
    }
    Ok(ExitCode::SUCCESS)
}

fn print_event(event: &ModeEvent, json: bool) {
    if json {
        let value = usm_client::report::event_json(event);
        println!("{value}");
    } else {
        println!("{}", event.describe());
    }
}
