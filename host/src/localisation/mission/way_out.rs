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
    /// The ring around the robot the estimate `e` cannot resolve: its disc, carved less 3σ at
    /// the body's reach and then dilated by 3σ of position, and a pixel, mm. What lies within
    /// it on the planning map is the readings' word, not the map's ([`super::escape`]).
    pub(super) fn unresolved_mm(&self, e: &Estimate) -> f64 {
        let r = self.cfg.localize.sensors.body_radius_mm;
        r + 2.0 * guard::GUARD_SIGMAS * e.spread_mm
            + guard::GUARD_SIGMAS * r * e.spread_rad
            + self.loc.map().mm_per_px()
    }

    /// May a straight from `here` to `goal` that starts nearer than `body_mm` to the planning
    /// map leave by it? The way out's rule for a step ([`super::escape`]): no square of the
    /// planning map beyond the unresolved ring comes within `body_mm` of it, and on the map
    /// with the marks it comes no nearer than the robot stands (nor within the body and 3σ where
    /// it stands farther), and it is at most a body's radius long. The way around's first legs
    /// from such a start are such steps
    /// ([`super::super::detour::way_around`]).
    pub(super) fn leaves(&self, here: (f64, f64), goal: (f64, f64), body_mm: f64) -> bool {
        let e = self.loc.estimate();
        let plan = self.planning_map();
        let len = (goal.0 - here.0).hypot(goal.1 - here.1);
        // (At most a body's radius, as a step of the way out: then the robot reads again.)
        let r = self.cfg.localize.sensors.body_radius_mm;
        if len <= 0.0 || len > r || plan.clearance_mm(here.0, here.1) >= body_mm {
            return false;
        }
        let d = ((goal.0 - here.0) / len, (goal.1 - here.1) / len);
        let near = self.unresolved_mm(&e);
        escape::step_limit(&plan, here, d, body_mm, near, len) >= len
            && escape::real_limit(self.loc.map(), here, d, body_mm + 3.0 * e.spread_mm, len) >= len
    }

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
            let real_body = body + 3.0 * e.spread_mm;
            let search = 2.0 * self.unseen.reach_mm();
            let Some(out) = escape::way_out(
                &plan,
                self.loc.map(),
                here,
                (need, body, self.unresolved_mm(&e)),
                search,
            ) else {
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
                .min(escape::step_limit(&plan, here, d, body, self.unresolved_mm(&e), r))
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
