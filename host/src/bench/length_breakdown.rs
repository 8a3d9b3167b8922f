//! Where a plan's length goes: its legs sorted into lanes, completion pieces, spurs and links,
//! read from the plan file alone (so it works on any plan `isoc plan` wrote).
//!
//! *Method.* The planner writes every visit as an auxiliary route to its entry and one main leg
//! to its exit ([`crate::planfile::Leg`]), and every spur as an out-and-back of auxiliary legs
//! inserted at the nearest point of the path. So:
//! - *lanes*: main legs parallel to the beam (within [`PARALLEL_RAD`]);
//! - *pieces*: the other main legs (wall pieces between lane ends, boundary pieces along the
//!   region's contour, any other completion segment);
//! - *spurs*: auxiliary stretches that come back along themselves, waypoint for waypoint
//!   (`p, q1 .. qk, .., q1, p`), counted both ways;
//! - *links*: the remaining auxiliary legs: routes between visits, including the routes to and
//!   from point targets (a point target is a zero-length visit, so it leaves no leg of its own).
//!
//! Main legs parallel to the beam that are completion pieces (a wall piece along a wall
//! parallel to the lanes) count as lanes: the split is by geometry, not by the planner's item
//! kinds, which the plan file does not record.

use crate::planfile::{Leg, PlanFile};

/// Heading difference under which a main leg counts as parallel to the beam, radians.
pub const PARALLEL_RAD: f64 = 1e-3;

/// The length of a plan split by kind of leg, px.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Anatomy {
    /// Main legs parallel to the beam.
    pub lanes_px: f64,
    /// Number of lanes.
    pub lanes: usize,
    /// Other main legs (completion pieces).
    pub pieces_px: f64,
    /// Number of pieces.
    pub pieces: usize,
    /// Out-and-back auxiliary stretches, both ways.
    pub spurs_px: f64,
    /// Number of spurs.
    pub spurs: usize,
    /// The other auxiliary legs.
    pub links_px: f64,
    /// Heading changes over 5 degrees.
    pub turns: usize,
}

impl Anatomy {
    /// The whole length.
    pub fn total_px(&self) -> f64 {
        self.lanes_px + self.pieces_px + self.spurs_px + self.links_px
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Splits the plan's length (see the module docs).
pub fn anatomy(plan: &PlanFile) -> Anatomy {
    let w = &plan.waypoints_px;
    let n = w.len();
    let mut out = Anatomy::default();
    if n < 2 {
        return out;
    }
    // spurs: palindromes of auxiliary legs around a turning waypoint
    let mut spur_leg = vec![false; n - 1];
    let aux = |i: usize| plan.legs.get(i).is_none_or(|l| *l == Leg::Aux);
    for j in 1..n - 1 {
        // leg j-1 arrives at waypoint j, leg j leaves it; a spur tip has them mirrored
        let mut k = 0;
        while j > k && j + k + 1 < n && aux(j - k - 1) && aux(j + k) && w[j - k - 1] == w[j + k + 1]
        {
            k += 1;
        }
        if k > 0 && dist(w[j], w[j - 1]) > 0.0 {
            let len: f64 = (j - k..j).map(|i| dist(w[i], w[i + 1])).sum();
            if (j - k..j + k).all(|i| !spur_leg[i]) {
                for s in &mut spur_leg[j - k..j + k] {
                    *s = true;
                }
                out.spurs += 1;
                out.spurs_px += 2.0 * len;
            }
        }
    }
    let beam = plan.angle_deg.to_radians();
    let mut last_heading: Option<f64> = None;
    for i in 0..n - 1 {
        let (a, b) = (w[i], w[i + 1]);
        let d = dist(a, b);
        if d <= 0.0 {
            continue;
        }
        let heading = (b[1] - a[1]).atan2(b[0] - a[0]);
        if let Some(h) = last_heading {
            let turn = (heading - h + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
            if turn.abs() > 5f64.to_radians() {
                out.turns += 1;
            }
        }
        last_heading = Some(heading);
        if spur_leg[i] {
            continue;
        }
        match plan.legs.get(i).copied().unwrap_or(Leg::Aux) {
            Leg::Main => {
                // parallel to the beam either way
                if (heading - beam).sin().abs() < PARALLEL_RAD {
                    out.lanes += 1;
                    out.lanes_px += d;
                } else {
                    out.pieces += 1;
                    out.pieces_px += d;
                }
            }
            Leg::Aux => out.links_px += d,
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planfile::{MapInfo, PlanStats, PLAN_FILE_VERSION};

    fn plan_with(angle_deg: f64, pts: &[[f64; 2]], legs: &[Leg]) -> PlanFile {
        PlanFile {
            version: PLAN_FILE_VERSION,
            approach: "auto".into(),
            objective: "length".into(),
            angle_deg,
            robot_width_px: 17.0,
            margin_px: 0.0,
            coverage_goal_pct: 99.6,
            resolution_mm_per_px: 7.65,
            map: MapInfo {
                path: "x.png".into(),
                width: 200,
                height: 100,
                content_sha256: None,
                min_obstacle_area: 0,
            },
            start_px: pts[0],
            start_heading_deg: 0.0,
            waypoints_px: pts.to_vec(),
            waypoints_mm: pts.to_vec(),
            legs: legs.to_vec(),
            stats: PlanStats { regions: 1, ..PlanStats::default() },
            frame: None,
            origin: None,
            unknown_cells: None,
            start_m: None,
            start_yaw_deg: None,
            waypoints_m: None,
            missions: None,
            scale: None,
        }
    }

    #[test]
    fn lanes_pieces_spurs_links() {
        // beam at 0 degrees: a lane (main, along x), a link (aux), a piece (main, oblique), a
        // spur out and back (aux), another link
        let pts = [
            [0.0, 0.0],
            [100.0, 0.0],  // lane 100
            [100.0, 17.0], // link 17
            [130.0, 57.0], // piece 50
            [130.0, 67.0], // spur out 10
            [140.0, 67.0], // spur out 10
            [130.0, 67.0], // spur back
            [130.0, 57.0], // spur back
            [130.0, 40.0], // link 17
        ];
        let legs =
            [Leg::Main, Leg::Aux, Leg::Main, Leg::Aux, Leg::Aux, Leg::Aux, Leg::Aux, Leg::Aux];
        let a = anatomy(&plan_with(0.0, &pts, &legs));
        assert_eq!((a.lanes, a.pieces, a.spurs), (1, 1, 1));
        assert!((a.lanes_px - 100.0).abs() < 1e-9);
        assert!((a.pieces_px - 50.0).abs() < 1e-9);
        assert!((a.spurs_px - 40.0).abs() < 1e-9);
        assert!((a.links_px - 34.0).abs() < 1e-9);
        assert!((a.total_px() - 224.0).abs() < 1e-9);
        // a lane driven the other way is still a lane; at 90 degrees the x legs are pieces
        let b = anatomy(&plan_with(180.0, &pts, &legs));
        assert_eq!(b.lanes, 1);
        let c = anatomy(&plan_with(90.0, &pts, &legs));
        assert_eq!((c.lanes, c.pieces), (0, 2));
    }
}
