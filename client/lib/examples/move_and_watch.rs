//! Moves an axis and follows it, the way a lab script would:
//! `cargo run -p usm-client --example move_and_watch -- [INSTANCE] [POSITION]`
//! (defaults: instance `default`, position `36deg`; a running `usmd` on
//! the simulated motor is enough).

use std::process::ExitCode;
use std::time::Duration;

use usm_client::{Axis, Mode, Position, WaitOptions};

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let instance = args.next().unwrap_or_else(|| "default".to_string());
    let target = args.next().unwrap_or_else(|| "36deg".to_string());
    match run(&instance, &target) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!(
                "move_and_watch: {}",
                usm_shm_schema::cli::error_line(error.as_ref())
            );
            ExitCode::FAILURE
        }
    }
}

fn run(instance: &str, target: &str) -> Result<(), Box<dyn std::error::Error>> {
    let mut axis = Axis::open(instance)?;
    let state = axis.state()?;
    println!(
        "instance {instance}: mode {}, at {} counts",
        state.mode().map_or("unknown", Mode::name),
        state.position_counts
    );
    if state.mode() == Some(Mode::Disabled) {
        axis.enable()?;
    }
    // Follow the state before sending, so the wait sees the move's first tick.
    axis.follow_state()?;
    let mut stream = axis.stream()?;
    let ticket = axis.move_to(Position::parse(target)?)?;
    println!(
        "moving to {} counts (command {})",
        ticket.target_counts, ticket.command_id
    );
    let settled = axis.wait_settled(ticket, &WaitOptions::default())?;
    println!(
        "reached {} counts in {:.3} s, final error {} counts",
        settled.sample.position_counts, settled.seconds, settled.sample.error_counts
    );
    let mut samples = Vec::new();
    stream.next_batch(&mut samples, Duration::from_millis(100))?;
    let peak_phase = samples
        .iter()
        .map(|s| s.phase_deg.abs())
        .fold(0.0, f64::max);
    println!(
        "streamed {} samples of the move (seq {}…{}), {} missed, peak |phase| {peak_phase:.1}°",
        samples.len(),
        samples.first().map_or(0, |s| s.seq),
        samples.last().map_or(0, |s| s.seq),
        stream.missed()
    );
    for event in axis.events(Duration::from_millis(200))? {
        println!("event: {}", event.describe());
    }
    let stats = axis.stats()?;
    println!("{} ticks, {} overruns", stats.ticks, stats.overruns);
    let (report, pid) = axis.doctor()?;
    println!("usmd pid {pid}, self-check verdict {:?}", report.verdict());
    Ok(())
}
