//! The `Q` extension: the firmware crate `khepera-onboard` (map and mission transfers, on-board
//! planning, the mission executor, plan read-back), which the Cortex-M image (`embedded/`)
//! links too. This simulator drives its executor over the drive model ([`crate::model::Robot`]
//! is its [`Base`]).

pub use khepera_onboard::*;

use crate::model::Robot;

impl Base for Robot {
    fn halt(&mut self) {
        Robot::halt(self);
    }

    fn set_counters(&mut self, left: i32, right: i32) {
        Robot::set_counters(self, left, right);
    }

    fn set_profile(&mut self, max_speed: i32, acc: i32) {
        Robot::set_profile(self, max_speed, acc);
    }

    fn move_to(&mut self, left: i32, right: i32, profiled: bool) {
        Robot::move_to(self, left, right, profiled);
    }

    fn is_idle(&self) -> bool {
        Robot::is_idle(self)
    }
}
