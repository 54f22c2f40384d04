//! `usmctl events [--json] [--follow]`: the supervisor's changes of mode and
//! fault, the last 16 kept by the daemon, then (with --follow) new ones as
//! they come.

use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::time::Duration;

use anyhow::Result;
use usm_shm_schema::ModeEvent;
use usm_shm_schema::events::EVENT_HISTORY;

use usm_client::connection::{Connection, POLL_INTERVAL};

use super::Target;

/// How long to wait for the kept events to arrive.
const HISTORY_WAIT: Duration = Duration::from_millis(200);
/// State samples kept between polls while following: only whether they
/// still come matters.
const STATE_BUFFER: usize = 64;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// One JSON object per line instead of text.
    #[arg(long)]
    json: bool,
    /// Keep printing new events until Ctrl-C.
    #[arg(long)]
    follow: bool,
}

pub fn run(target: &Target, args: Args) -> Result<ExitCode> {
    let instance = &target.instance;
    let stop = super::stop_flag()?;
    let mut printed = 0;
    match &target.remote {
        Some(remote) => {
            let axis = remote.axis(target.host.as_deref(), instance)?;
            let wait = (!args.follow).then_some(HISTORY_WAIT);
            axis.follow_events(wait, &stop, |event| {
                print_event(&event, args.json);
                printed += 1;
            })?;
        }
        None => {
            let mut connection = Connection::open(instance)?;
            let subscriber =
                connection.subscriber::<ModeEvent>(&instance.services().events, EVENT_HISTORY)?;
            // Events are rare: the state, every tick, says the daemon is
            // still there (a follower of a daemon that died waited on).
            if args.follow {
                connection.subscribe_state_buffered(STATE_BUFFER)?;
            }
            let mut states = Vec::with_capacity(STATE_BUFFER);
            let mut last_state = std::time::Instant::now();
            let started = std::time::Instant::now();
            while !stop.load(Ordering::Relaxed) {
                while let Ok(Some(event)) = subscriber.receive() {
                    print_event(event.payload(), args.json);
                    printed += 1;
                }
                if !args.follow && started.elapsed() >= HISTORY_WAIT {
                    break;
                }
                if args.follow {
                    states.clear();
                    connection.drain_state_or_silence(&mut states, &mut last_state)?;
                }
                std::thread::sleep(POLL_INTERVAL);
            }
        }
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
