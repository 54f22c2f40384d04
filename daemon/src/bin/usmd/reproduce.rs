//! `usmd reproduce …`: the paper's results next to ours.

use anyhow::Result;
use usmd::motor::MotorParams;
use usmd::reproduce::{kp, table2};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub what: What,
}

#[derive(Debug, clap::Subcommand)]
pub enum What {
    /// Table 2: response time of the 0.72° → 36° step for eleven (n, m, d).
    Table2 {
        /// Print {"rows": […]} as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Figs. 9–10: Kp = 2 stalls in the dead-zone, Kp = 3 reaches the target.
    Kp {
        #[arg(long)]
        json: bool,
    },
}

pub fn run(args: Args) -> Result<()> {
    let motor = MotorParams::default();
    match args.what {
        What::Table2 { json } => print_table2(&table2::reproduce(motor)?, json),
        What::Kp { json } => {
            let cases = [kp::case(motor, 3.0)?, kp::case(motor, 2.0)?];
            if json {
                println!("{}", serde_json::json!({ "cases": cases }));
            } else {
                println!(
                    "0.72° → 36° (20 → 1000 counts), n=2 m=1 d=1, dead-zone {}°",
                    motor.dead_zone_deg
                );
                println!(
                    "{:>4}  {:>14}  {:>9}  {:>11}  {:>14}  {:>11}",
                    "Kp",
                    "response (s)",
                    "overshoot",
                    "final error",
                    "final position",
                    "final phase"
                );
                for c in &cases {
                    println!(
                        "{:>4}  {:>14}  {:>9}  {:>11}  {:>14}  {:>9.2}°{}",
                        c.kp,
                        c.response_time_s
                            .map_or("never".to_string(), |t| format!("{t:.4}")),
                        c.overshoot_counts,
                        c.final_error_counts,
                        c.final_position_counts,
                        c.final_phase_deg,
                        if c.final_phase_in_dead_zone {
                            " (in the dead-zone)"
                        } else {
                            ""
                        }
                    );
                }
                println!(
                    "paper: Kp = 3 tracks with zero error (Fig. 5); Kp = 2 stops short, phase ≈ 0 in the dead-zone (Figs. 9–10)"
                );
            }
            Ok(())
        }
    }
}

fn print_table2(table: &table2::Table2, json: bool) -> Result<()> {
    if json {
        println!("{}", serde_json::to_string(table)?);
        return Ok(());
    }
    println!(
        "Table 2, 0.72° → 36°, Kp = 3, λ = 1, ρ = 0.99, eq. (3) as printed (u0-history=commanded)"
    );
    println!(
        "{:>2} {:>2} {:>2}  {:>9}  {:>9}  {:>6}  {:>9}  {:>11}",
        "n", "m", "d", "paper (s)", "ours (s)", "ratio", "overshoot", "final error"
    );
    for r in &table.rows {
        println!(
            "{:>2} {:>2} {:>2}  {:>9.4}  {:>9}  {:>6}  {:>9}  {:>11}",
            r.n,
            r.m,
            r.d,
            r.paper_s,
            r.response_time_s
                .map_or("never".to_string(), |t| format!("{t:.4}")),
            r.ratio.map_or("-".to_string(), |v| format!("{v:.3}")),
            r.overshoot_counts,
            r.final_error_counts
        );
    }
    println!(
        "mean |ours − paper|/paper = {:.1} %; n = 1 rows are {:.2}–{:.2}× the (2, 1, 1) time",
        table.mean_relative_difference * 100.0,
        table.n1_slowdown_min,
        table.n1_slowdown_max
    );
    Ok(())
}
