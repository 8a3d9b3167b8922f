//! Before a `--compact` or `--onboard` mission: the robot must have the `Q` extension, and for
//! `--onboard` the robot plans the plan's map and the host checks what it planned.
//!
//! The on-board plan comes back as wheel targets (`PlanRead`, CRC-32 checked: the very moves
//! the robot will drive). The host dead-reckons them from the start the robot reports with the
//! drive constants of the robot's firmware ([`drive_config`]), turns the path they drive into a
//! plan file beside the original one (the same map, scale, robot width and margin), and checks
//! that as it checks any plan ([`plancheck`]: inside the map, the body and the margin clear of
//! every obstacle; [`crate::preflight`]: a robot at least as wide as the body, the margin the
//! drive can hold). A plan that fails is refused and nothing moves: the robot holds its plan
//! until `PlanDrive`.

use std::io::{Read, Write};

use khepera_protocol::frame::{
    set_cell, Body, FrameStatus, MapFrames, MapHeader, MissionAssembler, MissionHeader, PlanRead,
    WireMove,
};
use khepera_protocol::motion::{counts_to_mm, pose_from_counts, Move, MoveKind, Pose};

use crate::cmd::send::{
    compile_plan, drive_config, link_config, JournalFate, Mission, SendArgs, SendError,
};
use crate::error::eprint_line;
use crate::planfile::validate::{self as plancheck, Validated};
use crate::planfile::{Leg, PlanFile};
use crate::robot::{Clock, DevicePort, Link, RobotError};

use super::qport::QPort;
use super::{Mode, OnBoardError, ONBOARD_MAP_ID, PLAN_TIMEOUT};

/// Most moves a read-back plan may announce (the robot's own buffer is smaller: 16 384).
pub const MAX_READ_BACK_MOVES: u32 = 1 << 20;

/// A failure before anything was sent that moves the robot.
fn early(error: RobotError) -> SendError {
    SendError::Robot { error, confirmed: 0, moved: false, journal: JournalFate::None }
}

/// Checks that the robot on `port` has the `Q` extension (`--compact`, `--onboard`), and for
/// `--onboard` has it plan the map: returns the mission of the robot's plan (`None`: drive
/// `host`'s) and the port. Every reply is awaited on `clock` (the system clock for a real robot).
pub fn prepare<P: Read + Write, C: Clock + Clone>(
    args: &SendArgs,
    host: &Mission,
    port: P,
    port_name: &str,
    clock: C,
    quiet: bool,
) -> Result<(Option<Mission>, P), SendError> {
    let mode = Mode::of(args);
    if mode == Mode::Text {
        return Ok((None, port));
    }
    let log = |line: &str| {
        if !quiet {
            eprint_line(&format!("isoc send: {line}"));
        }
    };
    let cfg = link_config(args);
    let mut link = Link::new(DevicePort::new(port), port_name, clock.clone(), cfg);
    let firmware = link.version().map_err(|e| early(RobotError::Link(e)))?;
    let mut q = QPort::new(link.into_port(), port_name, clock, cfg);
    let version = q.probe()?;
    log(&format!("the robot has the Q extension (frame format {version})"));
    if mode == Mode::Compact {
        return Ok((None, q.into_port().into_inner()));
    }
    let drive = drive_config(args, Some(firmware))?;
    let plan = &host.plan;
    let map_path = plancheck::map_file(plan, &args.plan, args.map.as_deref());
    let map = crate::maps::load(&map_path)
        .map_err(|e| SendError::Input(format!("cannot read the map to upload: {e}")))?;
    let (header, bits) = map_frames(plan, &map)?;
    let frames = MapFrames::new(header, &bits)
        .map_err(|e| OnBoardError::Map(format!("the map does not fit a map transfer: {e}")))?;
    let n = frames.frame_count();
    log(&format!(
        "uploading the map ({} x {} cells, {n} frames); the robot plans it for a robot {:.1} mm wide (the plan's width and twice its margin)",
        header.width, header.height, header.robot_width_mm
    ));
    for (i, body) in frames.enumerate() {
        let last = i + 1 == n;
        let timeout = if last { PLAN_TIMEOUT } else { q.timeout() };
        let status = q.frame(i as u16, body, timeout)?;
        if last && status != FrameStatus::Done {
            return Err(OnBoardError::Frame { what: "MapEnd".into(), status }.into());
        }
    }
    let (rh, wire) = read_back(&mut q, n as u16)?;
    let mut mission = robot_mission(host, &rh, &wire, drive)?;
    let passed = check(args, &mission, &map, &map_path)?;
    mission.validated = Validated::WithMap(map_path);
    log(&format!(
        "the robot planned {} waypoints, {} moves ({:.1} m); checked against the map: the body and the plan's margin clear of every obstacle, margin {:.2} mm for the drive's {:.2} mm",
        mission.plan.waypoints_mm.len(),
        mission.moves.len(),
        mission.total_mm() / 1000.0,
        plan.margin_px * plan.resolution_mm_per_px,
        passed
    ));
    log(&format!(
        "start: the robot plans from ({:.1}, {:.1}) mm, heading {:.2} deg: it must stand there",
        rh.start_x_mm, rh.start_y_mm, mission.plan.start_heading_deg
    ));
    Ok((Some(mission), q.into_port().into_inner()))
}

/// The map header and packed grid of `plan`'s map: the plan's start cell and heading, and a
/// robot as wide as the plan's with its margin on both sides.
fn map_frames(
    plan: &PlanFile,
    map: &crate::maps::Map,
) -> Result<(MapHeader, Vec<u8>), OnBoardError> {
    let (w, h) = (map.width(), map.height());
    let (Ok(w16), Ok(h16)) = (u16::try_from(w), u16::try_from(h)) else {
        return Err(OnBoardError::Map(format!(
            "the map is {w} x {h} cells: a map header holds at most 65535 a side"
        )));
    };
    let mut bits = vec![0u8; khepera_protocol::frame::packed_len(w16, h16)];
    for y in 0..h16 {
        for x in 0..w16 {
            set_cell(&mut bits, w16, x, y, !map.is_free(i64::from(x), i64::from(y)));
        }
    }
    let res = plan.resolution_mm_per_px;
    let cell = |v: f64, size: u16| (v.floor().max(0.0) as u64).min(u64::from(size) - 1) as u16;
    let header = MapHeader {
        map_id: ONBOARD_MAP_ID,
        width: w16,
        height: h16,
        resolution_mm: res as f32,
        robot_width_mm: ((plan.robot_width_px + 2.0 * plan.margin_px) * res) as f32,
        start_x: cell(plan.start_px[0], w16),
        start_y: cell(plan.start_px[1], h16),
        start_heading_rad: plan.start_heading_deg.to_radians() as f32,
    };
    Ok((header, bits))
}

/// The robot's plan, read back frame by frame into the protocol's assembler (chunk order and
/// CRC-32 checked).
fn read_back<P: Read + Write, C: Clock>(
    q: &mut QPort<P, C>,
    seq0: u16,
) -> Result<(MissionHeader, Vec<WireMove>), OnBoardError> {
    let seq = |i: u16| seq0.wrapping_add(i);
    let body = q.read(seq(0), Body::PlanRead(PlanRead { index: 0 }))?;
    let Body::MissionHeader(h) = body else {
        return Err(OnBoardError::Frame {
            what: "PlanRead".into(),
            status: FrameStatus::Malformed,
        });
    };
    if h.moves > MAX_READ_BACK_MOVES {
        return Err(OnBoardError::Frame { what: "PlanRead".into(), status: FrameStatus::Full });
    }
    let mut moves = vec![WireMove::default(); h.moves as usize];
    let mut asm = MissionAssembler::new(&mut moves);
    asm.accept(&Body::MissionHeader(h));
    let mut index = 1u16;
    loop {
        let body = q.read(seq(index), Body::PlanRead(PlanRead { index }))?;
        match asm.accept(&body) {
            Some(FrameStatus::Ok) => index = index.wrapping_add(1),
            Some(FrameStatus::Done) => break,
            other => {
                return Err(OnBoardError::Frame {
                    what: format!("PlanRead {index}"),
                    status: other.unwrap_or(FrameStatus::Malformed),
                })
            }
        }
    }
    let (h, got) = asm
        .mission()
        .ok_or(OnBoardError::Frame { what: "PlanRead".into(), status: FrameStatus::Mismatch })?;
    Ok((*h, got.to_vec()))
}

/// The mission of the robot's moves: each dead-reckoned from the start the robot reports, and
/// the plan file of the path they drive (a point after every straight).
fn robot_mission(
    host: &Mission,
    h: &MissionHeader,
    wire: &[WireMove],
    drive: khepera_protocol::motion::DriveConfig,
) -> Result<Mission, SendError> {
    let start =
        Pose::new(f64::from(h.start_x_mm), f64::from(h.start_y_mm), f64::from(h.start_heading_rad));
    let mut pose = start;
    let mut prev = (0i32, 0i32);
    let mut points = vec![[start.x_mm, start.y_mm]];
    let mut moves = Vec::with_capacity(wire.len());
    let mut distance_mm = Vec::with_capacity(wire.len());
    let mut total = 0.0;
    for w in wire {
        let (dl, dr) =
            (i64::from(w.left) - i64::from(prev.0), i64::from(w.right) - i64::from(prev.1));
        pose = pose_from_counts(pose, prev, (w.left, w.right), &drive);
        let straight = dl != 0 && dr != 0 && (dl > 0) == (dr > 0);
        if straight {
            points.push([pose.x_mm, pose.y_mm]);
            total += counts_to_mm((dl + dr).abs(), &drive) / 2.0;
        }
        let kind = if straight { MoveKind::Straight } else { MoveKind::Rotate };
        moves.push(Move {
            left: w.left,
            right: w.right,
            kind,
            pose_after: pose,
            pose_counts: pose,
        });
        distance_mm.push(total);
        prev = (w.left, w.right);
    }
    let res = host.plan.resolution_mm_per_px;
    let mut plan = host.plan.clone();
    plan.start_px = [start.x_mm / res, start.y_mm / res];
    plan.start_heading_deg = f64::from(h.start_heading_rad).to_degrees().rem_euclid(360.0);
    plan.waypoints_px = points.iter().map(|p| [p[0] / res, p[1] / res]).collect();
    plan.waypoints_mm = points;
    plan.legs = vec![Leg::Main; plan.waypoints_mm.len().saturating_sub(1)];
    plan.stats.length_mm = total;
    plan.stats.length_px = total / res;
    // (the robot's plan has no ROS frame of its own: the pixels are checked)
    plan.start_m = None;
    plan.start_yaw_deg = None;
    plan.waypoints_m = None;
    plan.missions = None;
    // The compiler's figures (rounding, duration) of the path the moves drive.
    let compiled = compile_plan(plan.clone(), drive)?;
    let est = compiled.stats.est_duration_s;
    let duration_s =
        distance_mm.iter().map(|d| if total > 0.0 { est * d / total } else { 0.0 }).collect();
    Ok(Mission {
        plan,
        drive,
        moves,
        stats: compiled.stats,
        distance_mm,
        duration_s,
        validated: Validated::WithoutMap,
    })
}

/// The checks of a plan file on the robot's plan; returns the margin the drive needs, mm.
fn check(
    args: &SendArgs,
    mission: &Mission,
    map: &crate::maps::Map,
    map_path: &std::path::Path,
) -> Result<f64, SendError> {
    let refused = |e: String| SendError::OnBoard(OnBoardError::Refused(e));
    plancheck::check_geometry(&mission.plan).map_err(|e| refused(e.to_string()))?;
    // The moves put the path's corners on whole pulses, up to the compiler's rounding bound
    // off the robot's exact plan (which kept the body and the whole margin clear): the path
    // they drive keeps the body and the margin less that rounding clear, and the margin must
    // hold the whole drive bound (the pre-flight check below), rounding included.
    let plan = &mission.plan;
    let bound = crate::robot::preflight::DriveMargin::for_plan(&mission.drive, plan);
    let rounding_mm = (bound.corner_mm + bound.heading_mm).max(mission.stats.max_rounding_error_mm);
    let mut driven = plan.clone();
    driven.margin_px = (plan.margin_px - rounding_mm / plan.resolution_mm_per_px).max(0.0);
    plancheck::check_on_map(&driven, map, map_path).map_err(|e| {
        refused(format!(
            "{e} (the path its whole-pulse moves drive, checked with the margin less the {rounding_mm:.3} mm the pulse rounding may take of it)"
        ))
    })?;
    let passed = crate::robot::preflight::check(
        &mission.plan,
        &args.plan,
        &mission.drive,
        &mission.stats,
        args.robot_diameter_mm,
    )
    .map_err(|e| refused(e.to_string()))?;
    for w in &passed.warnings {
        eprint_line(w);
    }
    Ok(passed.need_mm)
}
