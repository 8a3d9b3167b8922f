//! Moves from a corrected pose: what a localiser needs to drive the rest of a plan from where the
//! robot really is rather than where its wheel counts say.
//!
//! The motion compiler (`khepera_protocol::motion::Compiler`) plans every move from the pose its
//! integer targets reach, starting at the plan's first waypoint with the counters at zero.
//! [`compile_from`] starts it at any pose instead (a localiser's estimate) with the robot's
//! counters as they are: the targets are shifted by those counters, so they stay absolute and
//! can be driven with [`Driver::drive_move`](super::Driver::drive_move) at once, with no `I`.

use khepera_protocol::motion::{CompileError, Compiler, DriveConfig, Move, Pose};

/// The moves that drive a robot standing at `pose` (mm, image frame) with counters `counts`
/// through `waypoints_mm` (the plan's waypoints still ahead of it), as absolute targets.
pub fn compile_from(
    pose: Pose,
    counts: (i32, i32),
    waypoints_mm: &[(f64, f64)],
    cfg: &DriveConfig,
) -> Result<Vec<Move>, CompileError> {
    let mut wp = Vec::with_capacity(waypoints_mm.len() + 1);
    wp.push((pose.x_mm, pose.y_mm));
    wp.extend_from_slice(waypoints_mm);
    let mut c = Compiler::new(&wp, Some(pose.heading_rad), cfg);
    let mut moves = Vec::new();
    for (i, m) in c.by_ref().enumerate() {
        let shift = |t: i32, by: i32| t.checked_add(by);
        match (shift(m.left, counts.0), shift(m.right, counts.1)) {
            (Some(left), Some(right)) => moves.push(Move { left, right, ..m }),
            _ => return Err(CompileError::CounterOverflow { move_index: i }),
        }
    }
    match c.error() {
        Some(e) => Err(e),
        None => Ok(moves),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use khepera_protocol::motion::MoveKind;

    #[test]
    fn from_the_pose_a_move_reaches_the_rest_is_the_same_mission() {
        let cfg = DriveConfig::default();
        let plan = [(0.0, 0.0), (300.0, 0.0), (300.0, 150.0), (650.0, 150.0), (650.0, 420.0)];
        let all: Vec<Move> = Compiler::new(&plan, Some(0.0), &cfg).collect();
        // After each straight to a corner the robot stands there: recompiling from its
        // dead-reckoned pose and counters gives the same absolute targets for the rest.
        let mut checked = 0;
        for (k, m) in all.iter().enumerate().take(all.len() - 1) {
            let at = (m.pose_after.x_mm, m.pose_after.y_mm);
            let Some(corner) = plan.iter().position(|&p| p == at) else { continue };
            if m.kind != MoveKind::Straight || corner + 1 == plan.len() {
                continue;
            }
            let rest =
                compile_from(m.pose_counts, (m.left, m.right), &plan[corner + 1..], &cfg).unwrap();
            let t = |v: &[Move]| v.iter().map(|m| (m.left, m.right)).collect::<Vec<_>>();
            assert_eq!(t(&rest), t(&all[k + 1..]), "after move {k}");
            checked += 1;
        }
        assert_eq!(checked, 3, "the straights to the three inner corners");
    }

    #[test]
    fn a_corrected_pose_changes_the_next_move_only_as_needed() {
        let cfg = DriveConfig::default();
        // 2 mm to the left of where the counts say, after a 300 mm straight along +x: the next
        // move aims back at the corner.
        let pose = Pose::new(298.0, -2.0, 0.0);
        let moves = compile_from(pose, (6437, 6437), &[(300.0, 150.0)], &cfg).unwrap();
        let last = moves.last().unwrap();
        assert!(last.pose_counts.distance_mm(&Pose::new(300.0, 150.0, 0.0)) < 0.1);
        // The targets are the same moves from zero, shifted by the counters.
        let from_zero = compile_from(pose, (0, 0), &[(300.0, 150.0)], &cfg).unwrap();
        let shifted: Vec<_> = from_zero.iter().map(|m| (m.left + 6437, m.right + 6437)).collect();
        assert_eq!(moves.iter().map(|m| (m.left, m.right)).collect::<Vec<_>>(), shifted);
        let e = compile_from(pose, (i32::MAX, 0), &[(300.0, 150.0)], &cfg).unwrap_err();
        assert!(matches!(e, CompileError::CounterOverflow { .. }));
    }
}
