//! What `isoc send` tells its user: the start pose, the mission's size, where the robot is, what
//! is left, and the line a completed mission ends with.

use khepera_protocol::motion::{pose_from_counts, Pose};
use khepera_protocol::text::Command;

use crate::robot::command_text;

use super::mission::{Mission, SendOutcome};

pub(super) fn hms(s: f64) -> String {
    let s = s.max(0.0).round() as u64;
    format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
}

/// The start pose line.
pub fn start_text(m: &Mission) -> String {
    let p = &m.plan;
    let r = p.resolution_mm_per_px;
    format!(
        "start: place the robot at ({:.2}, {:.2}) px = ({:.1}, {:.1}) mm, heading {:.2} deg (image frame: x right, y down, degrees from +x towards +y)",
        p.start_px[0],
        p.start_px[1],
        p.start_px[0] * r,
        p.start_px[1] * r,
        p.start_heading_deg
    )
}

/// Where the robot stands when its counters read `counts` during move `index`: dead reckoning
/// from the pose the move starts at (mm, image frame).
pub fn pose_at(m: &Mission, index: usize, counts: (i32, i32)) -> Pose {
    let (pose, from) = match index.checked_sub(1).and_then(|i| m.moves.get(i)) {
        Some(prev) => (prev.pose_counts, (prev.left, prev.right)),
        None => {
            let w = m.plan.waypoints_mm.first().copied().unwrap_or([0.0, 0.0]);
            (Pose::new(w[0], w[1], m.plan.start_heading_deg.to_radians()), (0, 0))
        }
    };
    pose_from_counts(pose, from, counts, &m.drive)
}

/// [`pose_at`] in both frames, for messages: what the counters say, which is only as right as
/// the start pose the robot was put at (a robot that did not stand at the mission's start is
/// elsewhere, and its counters do not know).
pub fn where_text(m: &Mission, index: usize, counts: (i32, i32)) -> String {
    let p = pose_at(m, index, counts);
    let r = m.plan.resolution_mm_per_px;
    format!(
        "by its counters the robot stands at about ({:.1}, {:.1}) mm = ({:.2}, {:.2}) px, heading {:.1} deg, in move {} of {} (dead reckoning from the mission's start pose: elsewhere if it did not start there)",
        p.x_mm,
        p.y_mm,
        p.x_mm / r,
        p.y_mm / r,
        p.heading_rad.to_degrees().rem_euclid(360.0),
        index + 1,
        m.moves.len()
    )
}

/// Where the robot stood when move `index` started (the end of the move before it, or the
/// start), for a robot to be put back there.
pub fn last_confirmed_text(m: &Mission, index: usize) -> String {
    let from = match index.checked_sub(1).and_then(|i| m.moves.get(i)) {
        Some(prev) => (prev.left, prev.right),
        None => (0, 0),
    };
    let p = pose_at(m, index, from);
    let r = m.plan.resolution_mm_per_px;
    let which = match index {
        0 => "the mission's start is".to_string(),
        i => format!("the last confirmed move, move {i}, ended"),
    };
    format!(
        "{which} at ({:.1}, {:.1}) mm = ({:.2}, {:.2}) px, heading {:.1} deg",
        p.x_mm,
        p.y_mm,
        p.x_mm / r,
        p.y_mm / r,
        p.heading_rad.to_degrees().rem_euclid(360.0)
    )
}

/// The size and duration summary.
pub fn summary_text(m: &Mission) -> String {
    let s = &m.stats;
    format!(
        "mission: {} moves ({} rotations, {} straights), {} commands, {} bytes to send, {} bytes of acknowledgements; {:.1} m, {:.0} deg of turning; estimated {} driving + {:.1} s on the wire (plus R polls)",
        s.moves,
        s.rotations,
        s.straights,
        s.commands + 1,
        s.wire_bytes + Command::Version.wire_len() + 1,
        s.reply_bytes,
        s.path_length_mm / 1000.0,
        s.total_rotation_rad.to_degrees(),
        hms(s.est_duration_s),
        s.link_time_s
    )
}

/// The exact lines `isoc send` writes before the first poll, in order: the empty sync line,
/// `B`, the prelude (`I,l0,l0`, `J`), then one position command per move (each followed on the
/// wire by `R` polls).
pub fn dry_run_lines(m: &Mission) -> Vec<String> {
    let mut out = vec![String::new(), "B".to_string()];
    out.extend(
        khepera_protocol::motion::mission_commands(&m.moves, &m.drive).map(|c| command_text(&c)),
    );
    out
}

/// What is left from move index `next` on (move `next + 1` for people): moves, distance and
/// estimated driving time.
pub fn remaining_text(m: &Mission, next: usize) -> String {
    let before = |v: &[f64]| next.checked_sub(1).and_then(|i| v.get(i)).copied().unwrap_or(0.0);
    let n = m.moves.len();
    format!(
        "remaining: {} of {n} moves (from move {}), {:.1} of {:.1} m, estimated {} of {} driving",
        n - next.min(n),
        next + 1,
        (m.total_mm() - before(&m.distance_mm)) / 1000.0,
        m.total_mm() / 1000.0,
        hms(m.stats.est_duration_s - before(&m.duration_s)),
        hms(m.stats.est_duration_s)
    )
}

/// The line a completed mission ends with. Its counts add up to the mission's moves: those the
/// journal confirmed before, those a resume found done from the counters, those driven now.
pub fn complete_text(o: &SendOutcome) -> String {
    let r = &o.report;
    let before = o.first_move;
    let how = match (before, r.moves_found) {
        (0, 0) => format!("{} moves driven", r.moves_driven),
        (b, 0) => format!(
            "{} moves driven (moves {} to {}), {b} confirmed before",
            r.moves_driven,
            b + 1,
            o.moves
        ),
        (b, f) => format!(
            "{} moves driven (moves {} to {}), {f} found done from the robot's counters ({}), {b} confirmed before",
            r.moves_driven,
            b + f + 1,
            o.moves,
            match f {
                1 => format!("move {}", b + 1),
                _ => format!("moves {} to {}", b + 1, b + f),
            }
        ),
    };
    format!(
        "mission complete: {} moves: {how}; {} resets re-based, {} timeouts, {} garbled replies, {} re-sent commands, {} polls in {}",
        o.moves,
        r.rebases,
        r.link.timeouts,
        r.link.garbage,
        r.link.resends,
        r.polls,
        hms(r.elapsed_s)
    )
}
