//! The loop's wave generator (PI's WGO): a sine or triangle about a centre,
//! sampled in closed form each tick. Every wave starts and ends at its
//! lowest point, where a sine is at rest, so taking it up from a resting
//! reference and letting go of it after whole cycles never jumps the
//! velocity (a triangle turns with a velocity step by its nature).

use std::f64::consts::TAU;

use super::profile::Kinematic;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WaveShape {
    Sine,
    Triangle,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waveform {
    pub shape: WaveShape,
    pub center_counts: f64,
    pub amplitude_counts: f64,
    pub frequency_hz: f64,
    /// How long the wave runs; `f64::INFINITY` until stopped.
    pub duration_s: f64,
}

impl Waveform {
    /// Where the wave starts (and, after whole cycles, ends): its lowest point.
    pub fn start_counts(&self) -> f64 {
        self.center_counts - self.amplitude_counts
    }

    /// The highest speed on the wave, counts/s.
    pub fn peak_velocity_counts_per_s(&self) -> f64 {
        match self.shape {
            WaveShape::Sine => self.amplitude_counts * TAU * self.frequency_hz,
            WaveShape::Triangle => 4.0 * self.amplitude_counts * self.frequency_hz,
        }
    }

    /// The highest acceleration on the wave, counts/s² (a triangle's turns
    /// are steps of velocity, so none is given for it).
    pub fn peak_acceleration_counts_per_s2(&self) -> Option<f64> {
        match self.shape {
            WaveShape::Sine => Some(self.amplitude_counts * (TAU * self.frequency_hz).powi(2)),
            WaveShape::Triangle => None,
        }
    }

    /// The wave `time_s` after its start, held at its end once over.
    pub fn sample(&self, time_s: f64) -> Kinematic {
        let time_s = time_s.clamp(0.0, self.duration_s);
        let (amplitude, frequency) = (self.amplitude_counts, self.frequency_hz);
        match self.shape {
            WaveShape::Sine => {
                let omega = TAU * frequency;
                let (sin, cos) = (omega * time_s).sin_cos();
                Kinematic {
                    position_counts: self.center_counts - amplitude * cos,
                    velocity_counts_per_s: amplitude * omega * sin,
                    acceleration_counts_per_s2: amplitude * omega * omega * cos,
                }
            }
            WaveShape::Triangle => {
                let cycle = (frequency * time_s).fract();
                let speed = 4.0 * amplitude * frequency;
                let (position, velocity) = if cycle < 0.5 {
                    (self.start_counts() + 4.0 * amplitude * cycle, speed)
                } else {
                    (
                        self.center_counts + amplitude - 4.0 * amplitude * (cycle - 0.5),
                        -speed,
                    )
                };
                // At the end of the wave it rests where it is.
                let at_end = time_s >= self.duration_s;
                Kinematic {
                    position_counts: position,
                    velocity_counts_per_s: if at_end { 0.0 } else { velocity },
                    acceleration_counts_per_s2: 0.0,
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wave(shape: WaveShape) -> Waveform {
        Waveform {
            shape,
            center_counts: 100.0,
            amplitude_counts: 10.0,
            frequency_hz: 2.0,
            duration_s: 1.0,
        }
    }

    #[test]
    fn waves_start_and_end_at_their_lowest_point() {
        for shape in [WaveShape::Sine, WaveShape::Triangle] {
            let wave = wave(shape);
            assert!((wave.sample(0.0).position_counts - 90.0).abs() < 1e-9);
            assert!((wave.sample(0.25).position_counts - 110.0).abs() < 1e-9);
            assert!((wave.sample(5.0).position_counts - 90.0).abs() < 1e-9);
            assert!(wave.sample(5.0).velocity_counts_per_s.abs() < 1e-9);
        }
        let sine = wave(WaveShape::Sine);
        assert!(sine.sample(0.0).velocity_counts_per_s.abs() < 1e-12);
        assert!(
            (sine.sample(0.125).velocity_counts_per_s - sine.peak_velocity_counts_per_s()).abs()
                < 1e-9
        );
        let triangle = wave(WaveShape::Triangle);
        assert!((triangle.sample(0.1).velocity_counts_per_s - 80.0).abs() < 1e-9);
        assert!((triangle.sample(0.3).velocity_counts_per_s + 80.0).abs() < 1e-9);
    }
}
