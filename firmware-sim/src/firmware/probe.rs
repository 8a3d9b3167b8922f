//! What a test or the std shell hears from inside the simulation.

use super::Micros;
use crate::model::Pose;
use crate::onboard::OnBoardEvent;

/// Observer of what happens inside the simulation (trace samples, collisions, resets).
/// All methods default to doing nothing; `()` is the no-op observer.
pub trait Probe {
    /// A sample of the executed pose track.
    fn pose(&mut self, _t_us: Micros, _pose: &Pose) {}
    /// The body hit an obstacle at `pose` (the last collision-free pose); the robot stopped.
    fn collision(&mut self, _t_us: Micros, _pose: &Pose) {}
    /// An injected power-glitch reset happened.
    fn reset(&mut self, _t_us: Micros) {}
    /// The on-board mission executor (the `Q` extension) started, finished or stopped.
    fn onboard(&mut self, _t_us: Micros, _event: OnBoardEvent) {}
}

impl Probe for () {}
