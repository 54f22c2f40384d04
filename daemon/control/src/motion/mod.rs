//! Motion as a reference the controller tracks: jerk-limited (S-curve) or
//! trapezoidal moves planned in closed form from whatever state the
//! reference is in, the wave generator, and the on-target judgement. Pure code, like the rest
//! of this crate: the loop advances it a tick at a time, so does a test.

mod limits;
mod measured;
mod on_target;
mod profile;
mod ramp;
mod reference;
mod stream;
mod waveform;

pub use limits::{MotionLimits, MotionLimitsError};
pub use measured::MeasuredMotion;
pub use on_target::OnTarget;
pub use profile::{Kinematic, MAX_SEGMENTS, Profile};
pub use reference::{Motion, Reference};
pub use stream::{NoPoints, PointSource, StreamFollower, StreamPoint, StreamStatus};
pub use waveform::{WaveShape, Waveform};
