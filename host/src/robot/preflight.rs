//! Pre-flight checks of `isoc send`: a plan is driven only if the robot it is driven on can
//! follow it without touching a wall. They run after the plan's own checks
//! ([`crate::planfile::validate`]: its numbers agree, it is the map's, its path is body-clear) and
//! after the mission is compiled, before the port is opened: a refused plan never sends a byte
//! (exit 2), and the refusal gives the `isoc plan` command that makes one the robot can drive.
//!
//! # The robot's body
//! The plan's robot (`robot_width_px × resolution_mm_per_px`) must be at least as wide as the
//! robot's body: a Khepera III is [`KHEPERA3_BODY_MM`] across (`isoc send
//! --robot-diameter-mm` for another robot). A plan for a narrower robot keeps too little room
//! from the walls. A wider one is safe, but its lanes leave strips uncovered: a warning says so
//! when the strips are a pixel of the map wide or more.
//!
//! # The margin the drive can hold
//! A plan keeps its robot's centre `w/2 + margin` from every obstacle square, and with the
//! default margin of 0 it touches walls exactly. No drive follows a path exactly; the motion
//! compiler ([`khepera_protocol::motion`]) turns the plan into whole encoder pulses, and the
//! robot's centre departs from the planned path by at most the sum of ([`DriveMargin`]):
//! - **the corner error**, one pulse (`mm_per_pulse`): every move ends on whole counts;
//! - **the heading error over a straight**, `D · mm_per_pulse / (2 B)`: the heading can only be
//!   set in steps of a pulse over the wheel base `B`, and the half step left over bends a
//!   straight of length `D` sideways; `D` is the longest straight the map can hold, its
//!   diagonal (so the bound, and the margin that fixes a plan, do not depend on the plan);
//!   between two corners the track is a straight line, so it stays within the larger error of
//!   its two ends;
//! - **a turn in place**, half a pulse: the compiler lets the two wheels of a turn differ by one
//!   pulse to set the heading finely, which moves the centre by half a pulse;
//! - **what the compiler leaves out**: it merges waypoints within
//!   `merge_tolerance_mm` of a straight line and skips a turn that would move the robot less
//!   than half a pulse sideways;
//! - **the counter**, one pulse: the robot stands anywhere within a pulse of the whole count it
//!   reports, and a move is confirmed from those counts;
//! - with unequal wheels (`--wheel-ratio`), the largest bow of a straight driven as an arc
//!   (`max_sagitta_mm`).
//!
//! On the maps of `maps/` at 7.65 mm/px with the Khepera III's constants this is 1.0 mm
//! (02_003, 300 × 300 px) to 2.0 mm (03_001, 640 × 640 px). The compiler also measures the
//! corner error of the mission itself ([`MissionStats::max_rounding_error_mm`]); where that is
//! larger than the first two terms, it is used instead. A plan whose margin is below the sum is
//! refused with the margin, rounded up to a whole millimetre, that fixes it.
//!
//! Not covered (beyond a margin's reach, see README "On a real robot"): a robot whose wheels are
//! not what the drive settings say (a wheel base or diameters a little off, slip), which bends
//! a long straight by centimetres (`isoc calibrate`, `isoc send --localize`); a position
//! controller that stops a wheel short of its target (the sender's `--tolerance` confirms a move
//! a few pulses early only while the wheel still moves; the Khepera III's controller and the
//! simulator's end on the target).
//!
//! # The scale
//! The plan's scale is checked against its map by [`crate::planfile::validate`] (a ROS map's YAML),
//! and against the plan's own map-frame record; where it was assumed (an image map planned without
//! `--resolution`) a warning says so: the room's size in millimetres is then a guess.

use std::path::Path;

use khepera_protocol::motion::{DriveConfig, MissionStats};

use crate::planfile::PlanFile;

/// The body of a Khepera III, mm across (K-Team's manual: 130 mm diameter).
pub const KHEPERA3_BODY_MM: f64 = 130.0;

/// `robot_width_px` and `margin_px` are written to 4 decimals: half a unit of the last one, px.
const PX_ROUNDING: f64 = 0.00005;

/// The deviation of the robot's centre from the planned path the drive allows (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveMargin {
    /// Every move ends on whole counts: one pulse, mm.
    pub corner_mm: f64,
    /// Half a heading step over the longest straight, mm.
    pub heading_mm: f64,
    /// A turn in place with wheels a pulse apart: half a pulse, mm.
    pub turn_mm: f64,
    /// Merged waypoints and skipped turns, mm.
    pub merge_mm: f64,
    /// The counter's resolution: one pulse, mm.
    pub count_mm: f64,
    /// Unequal wheels: the bow of a straight driven as an arc, mm (0 with equal wheels).
    pub arc_mm: f64,
    /// The longest straight the bound assumes, mm.
    pub longest_straight_mm: f64,
}

impl DriveMargin {
    /// The bound for `drive` on a map whose longest straight is `longest_straight_mm`.
    pub fn new(drive: &DriveConfig, longest_straight_mm: f64) -> Self {
        let p = drive.mm_per_pulse;
        DriveMargin {
            corner_mm: p,
            heading_mm: longest_straight_mm * p / (2.0 * drive.wheel_base_mm),
            turn_mm: p / 2.0,
            merge_mm: drive.merge_tolerance_mm + p / 2.0,
            count_mm: p,
            arc_mm: if drive.wheel_ratio == 1.0 { 0.0 } else { drive.max_sagitta_mm },
            longest_straight_mm,
        }
    }

    /// The bound for `drive` on the plan's map (its diagonal at the plan's scale).
    pub fn for_plan(drive: &DriveConfig, plan: &PlanFile) -> Self {
        let (w, h) = (f64::from(plan.map.width), f64::from(plan.map.height));
        Self::new(drive, w.hypot(h) * plan.resolution_mm_per_px)
    }

    /// The bound, mm; `measured_corner_mm` is the compiler's largest corner error of the
    /// mission ([`MissionStats::max_rounding_error_mm`]), used where it exceeds the a-priori one.
    pub fn total_mm(&self, measured_corner_mm: f64) -> f64 {
        let rounding = (self.corner_mm + self.heading_mm).max(measured_corner_mm);
        rounding + self.turn_mm + self.merge_mm + self.count_mm + self.arc_mm
    }
}

/// Why `isoc send` refuses to drive a plan on this robot.
#[derive(Debug, thiserror::Error)]
pub enum Refusal {
    /// The plan's robot is narrower than the robot's body.
    #[error(
        "the plan is for a robot {plan_mm:.2} mm wide ({width_px} px at {resolution} mm/px), narrower than this robot's {body_mm} mm body (--robot-diameter-mm): it would drive the body into walls. Plan for this robot: {command}"
    )]
    Narrow {
        /// The plan's robot, mm.
        plan_mm: f64,
        /// The plan's robot, px.
        width_px: f64,
        /// The plan's scale.
        resolution: f64,
        /// The robot's body, mm.
        body_mm: f64,
        /// The `isoc plan` command that fixes it.
        command: String,
    },
    /// The plan's margin is below what the drive can hold.
    #[error(
        "the plan keeps a margin of {margin_mm:.2} mm from the walls, but driving it on whole encoder pulses ({pulse_mm} mm) moves the robot up to {need_mm:.2} mm off the planned path ({breakdown}): it would touch a wall. Plan with a margin: {command}"
    )]
    Margin {
        /// The plan's margin, mm.
        margin_mm: f64,
        /// What the drive needs, mm.
        need_mm: f64,
        /// One pulse, mm.
        pulse_mm: f64,
        /// The terms of the bound.
        breakdown: String,
        /// The `isoc plan` command that fixes it.
        command: String,
    },
}

/// What the pre-flight checks found acceptable but worth saying.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Passed {
    /// Warnings for stderr.
    pub warnings: Vec<String>,
    /// The margin the drive needs, mm.
    pub need_mm: f64,
}

/// Checks `plan` (read from `plan_path`) for a robot of `body_mm` driven with `drive`, whose
/// compiled mission has `stats` (see the module docs).
pub fn check(
    plan: &PlanFile,
    plan_path: &Path,
    drive: &DriveConfig,
    stats: &MissionStats,
    body_mm: f64,
) -> Result<Passed, Refusal> {
    let res = plan.resolution_mm_per_px;
    let width_mm = plan.robot_width_px * res;
    let margin_mm = plan.margin_px * res;
    let slack_mm = PX_ROUNDING * res;
    let bound = DriveMargin::for_plan(drive, plan);
    let need_mm = bound.total_mm(stats.max_rounding_error_mm);
    let fixed_width = width_mm.max(body_mm);
    let fixed_margin = if margin_mm + slack_mm >= need_mm { margin_mm } else { need_mm.ceil() };
    let command = || plan_command(plan, plan_path, fixed_width, fixed_margin);
    if width_mm + slack_mm < body_mm {
        return Err(Refusal::Narrow {
            plan_mm: width_mm,
            width_px: plan.robot_width_px,
            resolution: res,
            body_mm,
            command: command(),
        });
    }
    if margin_mm + slack_mm < need_mm {
        let b = &bound;
        let rounding = (b.corner_mm + b.heading_mm).max(stats.max_rounding_error_mm);
        return Err(Refusal::Margin {
            margin_mm,
            need_mm,
            pulse_mm: round_sig(drive.mm_per_pulse),
            breakdown: format!(
                "{rounding:.2} mm of pulse rounding over straights up to the map's {:.0} mm diagonal, {:.2} mm for turns in place, merged waypoints and the counter",
                b.longest_straight_mm,
                b.turn_mm + b.merge_mm + b.count_mm + b.arc_mm
            ),
            command: command(),
        });
    }
    let mut warnings = Vec::new();
    // Strips narrower than a pixel are below what the map (and its coverage count) can show:
    // 17 px at 7.65 mm/px is 130.05 mm, a Khepera III's body to within the map's grain.
    if width_mm - body_mm > res {
        warnings.push(format!(
            "warning: the plan is for a robot {width_mm:.2} mm wide, this one is {body_mm} mm: its lanes are farther apart than the body is wide, and leave strips up to {:.1} mm wide uncovered",
            width_mm - body_mm
        ));
    }
    if plan.scale.as_deref() == Some("assumed") {
        warnings.push(format!(
            "warning: the plan's scale, {res} mm/px, was assumed (its map has none, and isoc plan was given no --resolution): the mission is {:.1} m long only if the map is at that scale",
            plan.stats.length_mm / 1000.0
        ));
    }
    Ok(Passed { warnings, need_mm })
}

/// For `isoc plan`: a note when `plan`'s margin is below what a Khepera III's drive (its
/// default settings) can hold, so that `isoc send` would refuse it; `None` when it would not.
pub fn plan_note(plan: &PlanFile) -> Option<String> {
    let res = plan.resolution_mm_per_px;
    let margin_mm = plan.margin_px * res;
    let need_mm = DriveMargin::for_plan(&DriveConfig::default(), plan).total_mm(0.0);
    (margin_mm + PX_ROUNDING * res < need_mm).then(|| {
        format!(
            "note: isoc send drives this plan on a Khepera III only with a margin of at least {need_mm:.2} mm (driving on whole encoder pulses moves the robot that far off the path), it has {margin_mm:.2} mm: plan with --margin {} (10-20 mm for a real robot)",
            mm(need_mm.ceil())
        )
    })
}

/// Four significant digits, for messages.
fn round_sig(v: f64) -> f64 {
    let digits = 3 - v.abs().log10().floor() as i32;
    crate::planfile::round_to(v, digits.max(0))
}

/// A length in mm as the command line takes it, without trailing zeros.
fn mm(v: f64) -> String {
    let s = format!("{:.2}", crate::planfile::round_to(v, 2));
    let s = s.trim_end_matches('0').trim_end_matches('.');
    format!("{s}mm")
}

/// `word` quoted for a POSIX shell where it needs it.
fn shell_word(word: &str) -> String {
    let plain =
        word.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '/' | '.' | '_' | '-' | ':'));
    if plain && !word.is_empty() {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', r"'\''"))
    }
}

/// The `isoc plan` command that makes `plan` again for a robot `width_mm` wide with
/// `margin_mm`, from what the plan records: its map, scale, approach, objective, coverage goal,
/// speck filter, unknown cells and regions; written to `plan_path`. A `--start`,
/// `--start-heading` or `--angle` it was made with is not recorded, and must be added.
pub fn plan_command(plan: &PlanFile, plan_path: &Path, width_mm: f64, margin_mm: f64) -> String {
    let mut words = vec![
        "isoc".to_string(),
        "plan".into(),
        shell_word(&plan.map.path),
        "--robot-width".into(),
        mm(width_mm),
        "--margin".into(),
        mm(margin_mm),
    ];
    if plan.scale.as_deref() != Some("map") && plan.scale.as_deref() != Some("assumed") {
        words.extend(["--resolution".into(), plan.resolution_mm_per_px.to_string()]);
    }
    if plan.approach != "auto" {
        words.extend(["--approach".into(), shell_word(&plan.approach)]);
    }
    if plan.objective != "length" {
        words.extend(["--objective".into(), shell_word(&plan.objective)]);
    }
    // The goal is an f32 in the core, written to plan.json as its shortest decimal.
    let default_goal = f64::from(isoc_core::plan::DEFAULT_COVERAGE_GOAL_PCT);
    if (plan.coverage_goal_pct - default_goal).abs() > 1e-4 {
        words.extend(["--coverage-goal".into(), plan.coverage_goal_pct.to_string()]);
    }
    if plan.map.min_obstacle_area > 0 {
        words.extend(["--min-obstacle-area".into(), plan.map.min_obstacle_area.to_string()]);
    }
    if plan.unknown_cells.as_deref() == Some("free") {
        words.extend(["--unknown".into(), "free".into()]);
    }
    if plan.missions.is_some() {
        words.push("--all-regions".into());
    }
    words.extend(["-o".into(), shell_word(&plan_path.display().to_string())]);
    words.join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bound_grows_with_the_map_and_the_pulse() {
        let fw2 = DriveConfig::KHEPERA3_FW2;
        // 02_003 at 7.65 mm/px: 300 px square.
        let small = DriveMargin::new(&fw2, 300f64.hypot(300.0) * 7.65);
        let p = fw2.mm_per_pulse;
        let want = p + 3245.52 * p / 176.0 + p / 2.0 + (0.01 + p / 2.0) + p;
        assert!((small.total_mm(0.0) - want).abs() < 1e-3, "{small:?}");
        assert!((1.0..1.1).contains(&small.total_mm(0.0)), "{}", small.total_mm(0.0));
        // A measured corner error larger than the a-priori one replaces it.
        assert!(small.total_mm(5.0) > 5.0);
        // 03_001: 640 px square.
        let large = DriveMargin::new(&fw2, 640f64.hypot(640.0) * 7.65);
        assert!((1.9..2.0).contains(&large.total_mm(0.0)), "{}", large.total_mm(0.0));
        // A finer pulse (firmware 3.x) needs less.
        let fw3 = DriveMargin::new(&DriveConfig::KHEPERA3_FW3, 640f64.hypot(640.0) * 7.65);
        assert!(fw3.total_mm(0.0) < large.total_mm(0.0));
        // Unequal wheels add the bow of an arc.
        let arc = DriveConfig { wheel_ratio: 1.01, ..fw2 };
        let bowed = DriveMargin::new(&arc, 640f64.hypot(640.0) * 7.65);
        assert!((bowed.total_mm(0.0) - large.total_mm(0.0) - arc.max_sagitta_mm).abs() < 1e-9);
    }

    #[test]
    fn words_are_quoted_for_the_shell() {
        assert_eq!(shell_word("maps/03_001__640x640.png"), "maps/03_001__640x640.png");
        assert_eq!(shell_word("my map.png"), "'my map.png'");
        assert_eq!(shell_word("it's.png"), r"'it'\''s.png'");
        assert_eq!(mm(130.05), "130.05mm");
        assert_eq!(mm(2.0), "2mm");
        assert_eq!(mm(129.9998), "130mm");
    }
}
