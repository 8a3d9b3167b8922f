//! The mission's way out of the unseen ground: the steps [`super::super::escape`] chooses,
//! driven and sensed one by one by the mission's [`Run`].

use std::io::{Read, Write};

use khepera_protocol::motion::{aim_heading, Compiler, MoveKind, LINK_BAUD};

use super::super::escape::{self, MAX_ESCAPE_STEPS};
use super::super::guard;
use super::super::Estimate;
use super::{LocalizedError, Run};
use crate::robot::Clock;

impl<P: Read + Write, C: Clock> Run<'_, P, C> {
    /// A way out of the unseen ground, checked by the sensors as it goes ([`super::escape`]):
    /// until the way around's rule holds where the robot stands, face the way out, look into
    /// the gaps, read, and drive at most what the readings and the body rule allow. `Ok(true)`
    /// if the robot moved.
    pub(super) fn escape(&mut self, corner: usize) -> Result<bool, LocalizedError> {
        let m = self.cfg.localize.sensors;
        let r = m.body_radius_mm;
        let px = self.loc.map().mm_per_px();
        let need = self.detour_clearance_mm();
        let mut moved = false;
        for _ in 0..MAX_ESCAPE_STEPS {
            let e = self.loc.estimate();
            let here = (e.pose.x_mm, e.pose.y_mm);
            let plan = self.planning_map();
            if escape::holds(&plan, here, need) {
                break;
            }
            // The body and 3σ of a piece's drift; the ring the estimate cannot resolve: the
            // disc carved less 3σ at the body's reach, then dilated by 3σ of position.
            let body = r + 3.0 * self.cfg.lateral_sigma_mm;
            let near = |e: &Estimate| {
                r + 2.0 * guard::GUARD_SIGMAS * e.spread_mm
                    + guard::GUARD_SIGMAS * r * e.spread_rad
                    + px
            };
            let real_body = body + 3.0 * e.spread_mm;
            let search = 2.0 * self.unseen.reach_mm();
            let Some(out) =
                escape::way_out(&plan, self.loc.map(), here, (need, body, near(&e)), search)
            else {
                break;
            };
            let drive = self.drive_config(&e);
            let aim = aim_heading(here, out, &drive);
            // Look into the gaps either side of the way out, then face it and read.
            self.scan(corner, aim)?;
            let e = self.loc.estimate();
            let ahead = (e.pose.x_mm + 100.0 * aim.cos(), e.pose.y_mm + 100.0 * aim.sin());
            let ends = [(e.pose.x_mm, e.pose.y_mm), ahead];
            let mut c =
                Compiler::new(&ends, Some(e.pose.heading_rad), &drive).final_approach(false);
            if let Some(mv) = c.next().filter(|mv| mv.kind == MoveKind::Rotate) {
                self.drive(&mv)?;
                self.sense(corner, mv.kind)?;
            }
            let e = self.loc.estimate();
            let here = (e.pose.x_mm, e.pose.y_mm);
            let plan = self.planning_map();
            let h = e.pose.heading_rad;
            let d = (h.cos(), h.sin());
            let stopping = guard::stopping_mm(&drive, LINK_BAUD, self.cfg.mission.poll_interval);
            let seen = self
                .last_ir
                .map(|ir| guard::free_travel(&m, &ir, true).map_or(m.ir_range_mm, |b| b.travel_mm))
                .unwrap_or(0.0);
            let to_out = (out.0 - here.0).hypot(out.1 - here.1);
            let step = to_out
                .min(r)
                .min(seen - stopping)
                .min(escape::step_limit(&plan, here, d, body, near(&e), r))
                .min(escape::real_limit(self.loc.map(), here, d, real_body, r));
            if step < px {
                break;
            }
            let goal = (here.0 + step * d.0, here.1 + step * d.1);
            let ends = [here, goal];
            let mut c = Compiler::new(&ends, Some(h), &drive).final_approach(false);
            let Some(mv) = c.next().filter(|mv| mv.kind == MoveKind::Straight) else {
                break;
            };
            self.drive(&mv)?;
            self.sense(corner, mv.kind)?;
            moved = true;
        }
        Ok(moved)
    }
}
