//! `usmd reproduce figures`: every figure of docs/reproduction.md.

use anyhow::Result;
use usmd::reproduce::{PAPER_KP, PERIOD_NS, dead_zone, kp, standstill, thermal, tracking};

/// Writes the PNG figures into `out`.
pub fn write_all(
    motor: usm_control::motor::MotorParams,
    base: &usm_control::ControllerConfig,
    out: &std::path::Path,
) -> Result<()> {
    use usm_control::SelfTuningController;
    use usm_plot::draw;
    use usmd::reproduce::{figures, paper_step};

    std::fs::create_dir_all(out)
        .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", out.display()))?;
    let mut written = Vec::new();
    let mut save = |name: &str, figure: &usm_plot::Figure| -> Result<()> {
        let path = out.join(name);
        draw(figure, &path)?;
        written.push(path);
        Ok(())
    };
    let kp3 = kp::run(motor, base, PAPER_KP)?;
    let kp2 = kp::run(motor, base, 2.0)?;
    save("fig5-position.png", &figures::fig5_position(&kp3, PAPER_KP))?;
    save(
        "fig6-phase.png",
        &figures::fig6_phase(&kp3, motor.dead_zone_deg),
    )?;
    save("fig7-a.png", &figures::fig7_a(&kp3))?;
    save("fig8-b.png", &figures::fig8_b(&kp3))?;
    save(
        "fig9-10-kp2.png",
        &figures::fig9_10_kp2(&kp2, motor.dead_zone_deg),
    )?;

    let heating = thermal::reproduce(motor, base, thermal::RUN_TICKS)?;
    save("thermal.png", &figures::thermal(&heating))?;

    let wide = dead_zone::wide(motor);
    let report = dead_zone::reproduce(motor, base, dead_zone::RUN_TICKS)?;
    let single = |learning: bool| -> Result<usmd::offline::StepRun> {
        let controller = SelfTuningController::new(dead_zone::with_learning(base, learning))?;
        Ok(paper_step(wide, controller, true)?)
    };
    let every_s = dead_zone::STEP_EVERY_TICKS as f64 * f64::from(PERIOD_NS) * 1e-9;
    save(
        "dead-zone-steps.png",
        &figures::dead_zone_steps(&report, every_s),
    )?;
    save(
        "dead-zone-approach.png",
        &figures::dead_zone_approach(wide.dead_zone_deg, &single(false)?, &single(true)?),
    )?;

    let rest = standstill::reproduce(motor, *base, standstill::REST_TICKS)?;
    save("standstill-trace.png", &figures::standstill_trace(&rest))?;
    save("standstill-steps.png", &figures::standstill_steps(&rest))?;

    let (amplitude_deg, frequency_hz) = (10.0, 1.0);
    let wave = tracking::wave(&motor, amplitude_deg, frequency_hz);
    let pid = usmd::reproduce::pid_tuning::tune_on_cold_motor(motor)?;
    let paper = usmd::reproduce::paper_controller(base, 2, 1, 1, PAPER_KP)?;
    let ours = tracking::track(motor, SelfTuningController::new(*base)?, wave, true)?;
    let theirs = tracking::track(
        motor,
        usm_control::PidController::new(pid.config())?,
        wave,
        true,
    )?;
    let printed = tracking::track(motor, SelfTuningController::new(paper)?, wave, true)?;
    save(
        "tracking-sine.png",
        &usmd::reproduce::tracking_figures::sine(
            &[
                ("self-tuning", &ours),
                ("PID", &theirs),
                ("paper as printed", &printed),
            ],
            amplitude_deg,
            frequency_hz,
        ),
    )?;
    let grid = tracking::reproduce(motor, base)?;
    save(
        "tracking-grid.png",
        &usmd::reproduce::tracking_figures::grid(&grid, &[1.0, 10.0]),
    )?;
    for path in written {
        println!("wrote {}", path.display());
    }
    Ok(())
}
