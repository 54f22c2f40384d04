//! The family's steps made one after another on one controller, as a user
//! makes them, instead of each on a fresh one (`usmd reproduce family`):
//! what the controller carries from one move to the next (its estimate,
//! the lag, the dead-zone learnt) shows here. Noise-free motors only: the
//! steps are judged on the raw reading, which noise moves.
//!
//! `cargo run --release -p usmd --example family_in_sequence -- [SEED…]`
//! (default: the family's seed and seeds 1–4, about 2 s). Each motor goes
//! 0 → 20 → 0 → −20 → 0 → 980 → 0 → −980 → 0 → 10 000 → 0 → −10 000 → 0,
//! each move given its bound plus 1.5 s, and is judged as the family
//! judges a step (`Member::judge_step`): no final error, no overshoot,
//! 980-count moves settled within 1.3× the bound.

use anyhow::{Context, Result};
use usm_control::{ControllerConfig, SelfTuningController};
use usmd::loop_body::LoopCommand;
use usmd::offline::{StepSeries, run_script};
use usmd::reproduce::family::{FAMILY_SEED, HOLD_AFTER_S, Member, members};

const PERIOD_NS: u32 = 1_024_000;
const TARGETS: [i64; 12] = [20, 0, -20, 0, 980, 0, -980, 0, 10_000, 0, -10_000, 0];

/// What `member`'s moves in sequence missed.
#[derive(Default)]
struct Misses {
    /// Each miss in words (none: every target met on every move).
    words: Vec<String>,
    /// Moves that passed their target, and the furthest, counts.
    overshoots: usize,
    worst_overshoot_counts: i64,
}

fn misses(member: &Member) -> Result<Misses> {
    let period_s = f64::from(PERIOD_NS) * 1e-9;
    let mut script = Vec::new();
    let mut steps = Vec::new();
    let (mut tick, mut from) = (1u64, 0i64);
    for (index, &counts) in TARGETS.iter().enumerate() {
        let id = index as u64 + 1;
        script.push((tick, LoopCommand::SetpointAbsolute { id, counts }));
        steps.push((id, counts));
        tick += ((member.bound_s(counts - from) + HOLD_AFTER_S) / period_s).ceil() as u64;
        from = counts;
    }
    let controller = SelfTuningController::new(ControllerConfig::default())?;
    let motor = usm_control::motor::MotorParams {
        initial_position_counts: 0,
        ..member.motor
    };
    let series = run_script(
        motor,
        controller,
        PERIOD_NS,
        script,
        tick,
        StepSeries::new(0, &steps, period_s),
    )
    .context("the simulated loop")?;
    let mut missed = Misses::default();
    for step in &series.steps {
        let travel = step.to_counts - step.from_counts;
        let name = format!("{} → {}", step.from_counts, step.to_counts);
        let judged = member.judge_step(
            travel,
            step.final_error_counts,
            step.overshoot_counts,
            step.response_time_s,
        );
        if judged.final_error {
            let words = format!("{name}: error {}", step.final_error_counts);
            missed.words.push(words);
        }
        if judged.overshoot {
            let words = format!("{name}: overshoot {}", step.overshoot_counts);
            missed.words.push(words);
            missed.overshoots += 1;
            missed.worst_overshoot_counts =
                missed.worst_overshoot_counts.max(step.overshoot_counts);
        }
        if judged.settle {
            let ratio = step
                .response_time_s
                .map_or(f64::INFINITY, |s| s / member.bound_s(travel));
            let words = format!("{name}: settle {ratio:.2}× the bound");
            missed.words.push(words);
        }
    }
    Ok(missed)
}

fn main() -> Result<()> {
    let seeds: Vec<u64> = match std::env::args().skip(1).collect::<Vec<_>>() {
        args if args.is_empty() => vec![FAMILY_SEED, 1, 2, 3, 4],
        args => args
            .iter()
            .map(|arg| {
                arg.parse()
                    .with_context(|| format!("seed {arg:?}: use a whole number"))
            })
            .collect::<Result<_>>()?,
    };
    let (mut motors, mut met, mut overshoots, mut worst) = (0, 0, 0, 0);
    for seed in seeds {
        for member in members(seed) {
            if member.noisy() {
                continue;
            }
            motors += 1;
            let missed = misses(&member)?;
            overshoots += missed.overshoots;
            worst = worst.max(missed.worst_overshoot_counts);
            if missed.words.is_empty() {
                met += 1;
            } else {
                let words = missed.words.join(", ");
                println!("seed {seed} motor {:2}: {words}", member.index);
            }
        }
    }
    println!(
        "{met} of {motors} noise-free motors meet every target on all {} moves; \
         {overshoots} moves pass their target, by {worst} counts at most",
        TARGETS.len()
    );
    Ok(())
}
