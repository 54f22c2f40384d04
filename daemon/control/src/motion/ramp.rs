//! Closed forms for one change of speed that starts and ends at zero
//! acceleration: how long it takes, how far it goes, and, inverted, the
//! fastest speed from which one can still slow to a given speed within a
//! distance. No iteration: a planner built on these costs the same every
//! time (LinuxCNC replaced its per-cycle solver with the same identities).

use super::limits::MotionLimits;

/// Time to change the speed by `speed_change` (≥ 0), seconds: a triangle
/// of acceleration below the limit, else a trapezoid that reaches it; a
/// step of acceleration without a jerk limit.
pub(crate) fn duration_s(speed_change: f64, limits: &MotionLimits) -> f64 {
    let acceleration = limits.acceleration_counts_per_s2;
    match limits.jerk_counts_per_s3 {
        None => speed_change / acceleration,
        Some(jerk) if speed_change <= acceleration * acceleration / jerk => {
            2.0 * (speed_change / jerk).sqrt()
        }
        Some(jerk) => acceleration / jerk + speed_change / acceleration,
    }
}

/// Distance covered while the speed goes from `from` to `to`. The
/// acceleration is symmetric in time, so the mean speed is the midpoint.
pub(crate) fn distance(from: f64, to: f64, limits: &MotionLimits) -> f64 {
    0.5 * (from + to) * duration_s((to - from).abs(), limits)
}

/// The highest speed (≥ `end_speed` ≥ 0) from which a ramp down to
/// `end_speed` fits within `distance`.
pub(crate) fn max_start_speed(distance: f64, end_speed: f64, limits: &MotionLimits) -> f64 {
    if distance <= 0.0 {
        return end_speed;
    }
    let acceleration = limits.acceleration_counts_per_s2;
    let Some(jerk) = limits.jerk_counts_per_s3 else {
        return (end_speed * end_speed + 2.0 * acceleration * distance).sqrt();
    };
    let change_at_limit = acceleration * acceleration / jerk;
    let distance_at_limit = (end_speed + 0.5 * change_at_limit) * 2.0 * acceleration / jerk;
    let change = if distance <= distance_at_limit {
        // d = (v_end + Δv/2)·2√(Δv/J): with s = √Δv, s³ + 2·v_end·s − d·√J = 0,
        // whose one real root Cardano gives.
        let p = 2.0 * end_speed;
        let q = -distance * jerk.sqrt();
        let root = (0.25 * q * q + p * p * p / 27.0).sqrt();
        let s = (-0.5 * q + root).cbrt() + (-0.5 * q - root).cbrt();
        s * s
    } else {
        // d = (v_end + Δv/2)(A/J + Δv/A): a quadratic in Δv.
        let a = 0.5 / acceleration;
        let b = end_speed / acceleration + 0.5 * acceleration / jerk;
        let c = end_speed * acceleration / jerk - distance;
        (-b + (b * b - 4.0 * a * c).max(0.0).sqrt()) / (2.0 * a)
    };
    end_speed + change.max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits(jerk: Option<f64>) -> MotionLimits {
        MotionLimits::new(1e9, 14_000.0, jerk).unwrap()
    }

    /// Inverting the distance gives back the speed, in every regime.
    #[test]
    fn max_start_speed_inverts_the_distance() {
        for jerk in [None, Some(560_000.0), Some(50_000.0)] {
            let limits = limits(jerk);
            for end_speed in [0.0, 10.0, 300.0, 5000.0] {
                for change in [0.01, 1.0, 50.0, 349.0, 351.0, 4000.0, 60_000.0] {
                    let start = end_speed + change;
                    let d = distance(start, end_speed, &limits);
                    let found = max_start_speed(d, end_speed, &limits);
                    assert!(
                        (found - start).abs() <= 1e-6 * start.max(1.0),
                        "jerk {jerk:?}, {start} → {end_speed}: found {found}"
                    );
                }
            }
        }
    }
}
