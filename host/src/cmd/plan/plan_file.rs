//! A planner's result in the plan file's terms: the path in pixels, millimetres and the map
//! frame, its legs and figures, and the file with every mission.

use isoc_core::plan::LegKind;

use crate::maps::map_frame::MAP_FRAME_ID;
use crate::planfile::{
    heading_deg, round_to, Leg, MapInfo, Mission, PlanFile, PlanStats, PLAN_FILE_VERSION,
};
use crate::planner::Planned;

use super::{shown, Ctx};

/// The path of one plan in the plan file's terms.
struct Body {
    angle_deg: f64,
    start_px: [f64; 2],
    start_m: [f64; 2],
    start_heading_deg: f64,
    start_yaw_deg: f64,
    px: Vec<[f64; 2]>,
    mm: Vec<[f64; 2]>,
    m: Vec<[f64; 2]>,
    legs: Vec<Leg>,
    stats: PlanStats,
}

/// The waypoint coordinate as the shortest decimal that reads back as the planner's `f32`: the
/// exact clearance the planner proved holds for the file's numbers (to within half an `f32`
/// step), without the noise digits of the `f64` widening.
fn shortest(v: f32) -> f64 {
    format!("{v}").parse().unwrap_or(f64::from(v))
}

/// Decimal places of `waypoints_m`: nanometres.
const METRE_DECIMALS: i32 = 9;

fn body(ctx: &Ctx, planned: &Planned, start_heading: Option<f64>) -> Body {
    let res = ctx.scale.mm_per_px;
    let s = &planned.summary;
    let st = &s.stats;
    let px: Vec<[f64; 2]> =
        planned.waypoints.iter().map(|w| [shortest(w.p.x), shortest(w.p.y)]).collect();
    let mm: Vec<[f64; 2]> =
        px.iter().map(|p| [round_to(p[0] * res, 2), round_to(p[1] * res, 2)]).collect();
    let in_m = |p: [f64; 2]| {
        let (x, y) = ctx.frame.to_map((p[0], p[1]));
        [round_to(x, METRE_DECIMALS), round_to(y, METRE_DECIMALS)]
    };
    let m: Vec<[f64; 2]> = px.iter().map(|&p| in_m(p)).collect();
    let legs: Vec<Leg> = planned
        .waypoints
        .iter()
        .skip(1)
        .map(|w| match w.leg {
            LegKind::Main => Leg::Main,
            LegKind::Auxiliary => Leg::Aux,
        })
        .collect();
    let first_heading = px
        .windows(2)
        .find_map(|w| heading_deg((w[0][0], w[0][1]), (w[1][0], w[1][1])))
        .unwrap_or(0.0);
    let heading = start_heading.unwrap_or(first_heading).rem_euclid(360.0);
    let yaw = ctx.frame.heading_to_map(heading.to_radians()).to_degrees().rem_euclid(360.0);
    let start_px = [shortest(s.start.x), shortest(s.start.y)];
    let length_px = f64::from(st.length_px);
    Body {
        angle_deg: round_to(f64::from(s.angle_rad).to_degrees(), 3),
        start_px,
        start_m: in_m(start_px),
        start_heading_deg: round_to(heading, 3),
        start_yaw_deg: round_to(yaw, 3),
        px,
        mm,
        m,
        legs,
        stats: PlanStats {
            length_px: round_to(length_px, 2),
            length_mm: round_to(length_px * res, 1),
            main_length_px: round_to(f64::from(st.main_length_px), 2),
            aux_length_px: round_to(f64::from(st.aux_length_px), 2),
            coverage_pct: round_to(f64::from(st.coverage_pct), 3),
            coverable_px: u64::from(st.coverable_px),
            covered_px: u64::from(st.covered_px),
            free_px: u64::from(st.free_px),
            unreachable_px: u64::from(st.unreachable_px),
            turns: u64::from(st.turns),
            turning_deg: round_to(f64::from(st.turning_rad).to_degrees(), 1),
            main_segments: u64::from(st.main_segments),
            regions: u64::from(st.regions),
            plan_ms: round_to(planned.plan_ms, 3),
            workspace_bytes: planned.workspace_bytes as u64,
            extra_targets: u64::from(st.extra_targets),
            skipped: u64::from(st.skipped),
            specks_removed: u64::from(st.specks_removed),
        },
    }
}

pub(super) fn plan_file(ctx: &Ctx, runs: &[Planned]) -> PlanFile {
    let args = ctx.args;
    let first = body(ctx, &runs[0], args.start_heading);
    let missions = args.all_regions.then(|| {
        runs.iter()
            .enumerate()
            .map(|(i, p)| {
                let b = if i == 0 { body(ctx, p, args.start_heading) } else { body(ctx, p, None) };
                Mission {
                    mission: i as u32 + 1,
                    angle_deg: b.angle_deg,
                    start_px: b.start_px,
                    start_m: b.start_m,
                    start_heading_deg: b.start_heading_deg,
                    start_yaw_deg: b.start_yaw_deg,
                    waypoints_px: b.px,
                    waypoints_mm: b.mm,
                    waypoints_m: b.m,
                    legs: b.legs,
                    stats: b.stats,
                }
            })
            .collect()
    });
    PlanFile {
        version: PLAN_FILE_VERSION,
        approach: runs[0].summary.approach.name().to_string(),
        objective: args.objective.name().to_string(),
        angle_deg: first.angle_deg,
        robot_width_px: round_to(ctx.robot_px, 4),
        margin_px: round_to(ctx.margin_px, 4),
        coverage_goal_pct: shortest(args.coverage_goal),
        resolution_mm_per_px: ctx.scale.mm_per_px,
        map: MapInfo {
            path: shown(&args.map),
            width: ctx.map.width() as u32,
            height: ctx.map.height() as u32,
            content_sha256: Some(ctx.map_sha256.clone()),
            min_obstacle_area: args.min_obstacle_area,
        },
        start_px: first.start_px,
        start_heading_deg: first.start_heading_deg,
        waypoints_px: first.px,
        waypoints_mm: first.mm,
        legs: first.legs,
        stats: first.stats,
        frame: Some(MAP_FRAME_ID.to_string()),
        origin: Some(ctx.frame.origin.to_array()),
        unknown_cells: Some(args.unknown.name().to_string()),
        start_m: Some(first.start_m),
        start_yaw_deg: Some(first.start_yaw_deg),
        waypoints_m: Some(first.m),
        missions,
        scale: Some(
            match (ctx.scale.known, args.resolution) {
                (false, _) => "assumed",
                (true, Some(_)) => "given",
                (true, None) => "map",
            }
            .to_string(),
        ),
    }
}
