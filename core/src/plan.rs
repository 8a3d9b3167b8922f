//! The ISOC algorithm (paper, Section 2.3): Step A (map, robot), Step B (main lines and main
//! segments), Step C (visiting order and auxiliary segments), then completion and measurement.
//!
//! On top of the paper:
//! - the configuration space is exact for a disc robot, and only the region holding the start is
//!   covered (the rest is reported as unreachable);
//! - *completion*: lanes one robot width apart leave slivers uncovered along walls that are not
//!   parallel to the beam and in corners; the planner finds robot positions that cover them
//!   ([`completion_targets`]) and visits them as zero-length segments in the same tour;
//! - `auto` orients the beam by the length of the complete path rather than by `Gamma`.

use core::f32::consts::PI;
use core::fmt;

use crate::beam::{
    beam_cost, exhaustive_search, inertia_axis, quadrant_search, wall_directions, Beam, RowExtents,
};
use crate::boundary::boundary_pieces;
use crate::coverage::{
    completion_targets, count_uncovered_capsule, coverable_in_place, covered_free, rasterize_path,
    staircase_ripple, CoverageCount,
};
use crate::geometry::Point;
use crate::grid::bitplane::{plane_words, BitPlane, BitPlaneMut};
use crate::grid::cspace::{build_cspace, shift_clear, Clearance, Space};
use crate::grid::obstacles::Obstacles;
use crate::grid::regions::{extract_region, find_regions, remove_specks};
use crate::nearest::{nearest_scan, PathIndex};
use crate::route::{RouteError, RoutePath, Router};
use crate::segments::{cut_main_segments, MainSegment, TARGET_LINE, WALL_LINE};
use crate::tour::{improve_order, order_segments, OrderError, Visit};
use crate::workspace::Workspace;

/// How the beam is oriented.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Approach {
    /// Best of the candidate orientations by the length of the complete path (default):
    /// several orientations (main wall directions, inertia axis, the best minima of a proxy)
    /// built in full, each with both beams and three completion variants.
    Auto,
    /// `auto` in a hurry: the two main wall directions and the inertia axis estimated, the best
    /// one built with the uniform beam and point-target completion. About four times faster,
    /// paths about 2 % longer (for replanning on board).
    AutoQuick,
    /// The paper's first approach: slope search over `[0, pi)`.
    Exhaustive,
    /// The paper's second approach: four-quadrant map composition over `[0, pi/4]`.
    Quadrant,
    /// The paper's third approach: the map's inertia axis.
    Inertia,
    /// Boustrophedon cellular decomposition (the paper's baseline), swept along the better axis.
    Bcdc,
    /// BCDC swept along the best of four directions (0, 45, 90, 135 degrees).
    BcdcBest,
}

impl Approach {
    /// Every approach.
    pub const ALL: [Approach; 7] = [
        Approach::Auto,
        Approach::AutoQuick,
        Approach::Exhaustive,
        Approach::Quadrant,
        Approach::Inertia,
        Approach::Bcdc,
        Approach::BcdcBest,
    ];

    /// The three approaches of the paper.
    pub const PAPER: [Approach; 3] = [Approach::Exhaustive, Approach::Quadrant, Approach::Inertia];

    /// Command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Approach::Auto => "auto",
            Approach::AutoQuick => "auto-quick",
            Approach::Exhaustive => "exhaustive",
            Approach::Quadrant => "quadrant",
            Approach::Inertia => "inertia",
            Approach::Bcdc => "bcdc",
            Approach::BcdcBest => "bcdc-best",
        }
    }

    /// Parses a command-line name.
    pub fn from_name(s: &str) -> Option<Approach> {
        Approach::ALL.into_iter().find(|a| a.name() == s)
    }
}

/// What to plan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanParams {
    /// Robot (disc) diameter `w`, px; also the main line spacing `b`.
    pub robot_width_px: f32,
    /// Orientation approach.
    pub approach: Approach,
    /// Start point; `None`: the top-left corner of the largest region.
    pub start: Option<Point>,
    /// Speck filter: 8-connected obstacle components smaller than this many pixels are treated
    /// as free space (0 = off). At most [`crate::grid::regions::MAX_SPECK_AREA`].
    pub min_obstacle_area_px: u32,
    /// Force the beam orientation, degrees (skips the search).
    pub angle_deg: Option<f32>,
    /// Completion adds visits until this share of the coverable pixels is covered, percent
    /// (it picks the visits with the best gain per detour length first).
    pub coverage_goal_pct: f32,
    /// What a radian of turning costs when `auto` (and BCDC's sweep choice) compare complete
    /// paths, in px of straight driving: 0 compares lengths only (the paper's measure); the
    /// straight speed over the turn rate (in px) compares driving times.
    pub turn_cost_px_per_rad: f32,
    /// Safety margin, px: the robot's centre keeps at least `robot_width_px / 2 + margin_px`
    /// from every obstacle square and from the map border (exact geometry); coverage still
    /// counts what the body, `robot_width_px` wide, sweeps.
    pub margin_px: f32,
}

impl Default for PlanParams {
    fn default() -> Self {
        PlanParams {
            robot_width_px: 17.0,
            approach: Approach::Auto,
            start: None,
            min_obstacle_area_px: 0,
            angle_deg: None,
            coverage_goal_pct: DEFAULT_COVERAGE_GOAL_PCT,
            turn_cost_px_per_rad: 0.0,
            margin_px: 0.0,
        }
    }
}

/// Default of [`PlanParams::coverage_goal_pct`].
pub const DEFAULT_COVERAGE_GOAL_PCT: f32 = 99.6;

/// Kind of a leg of the path.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LegKind {
    /// Along a main segment.
    Main,
    /// An auxiliary segment (link between main segments, or to a completion target).
    #[default]
    Auxiliary,
}

/// A waypoint; `leg` is the kind of the leg that ends here (waypoint 0 is the start).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Waypoint {
    /// Position, px.
    pub p: Point,
    /// Kind of the leg arriving here.
    pub leg: LegKind,
}

/// Figures of a plan.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlanStats {
    /// Path length, px.
    pub length_px: f32,
    /// Length along main segments, px.
    pub main_length_px: f32,
    /// Length of auxiliary segments, px.
    pub aux_length_px: f32,
    /// Covered share of the coverable pixels, percent.
    pub coverage_pct: f32,
    /// Covered coverable pixels.
    pub covered_px: u32,
    /// Coverable pixels (free pixels within w/2 of the covered region's c-space).
    pub coverable_px: u32,
    /// Free pixels of the map (after the speck filter).
    pub free_px: u32,
    /// Free pixels no robot position in the covered region can reach.
    pub unreachable_px: u32,
    /// Number of c-space regions.
    pub regions: u32,
    /// Heading changes along the path.
    pub turns: u32,
    /// Summed absolute heading change, radians.
    pub turning_rad: f32,
    /// Number of main segments.
    pub main_segments: u32,
    /// Completion targets visited.
    pub extra_targets: u32,
    /// Segments or targets the router could not reach (left out of the path).
    pub skipped: u32,
    /// Obstacle specks removed by the filter.
    pub specks_removed: u32,
    /// The coverage goal was missed with completion out of room for more items: a workspace
    /// with more room ([`crate::workspace::WorkspaceLayout::for_map_with_targets`]) covers more.
    pub completion_capped: bool,
}

/// Result of [`plan`]: the path is `out[..waypoints]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanSummary {
    /// Approach used.
    pub approach: Approach,
    /// Beam orientation, radians in `[0, pi)` (image frame, from +x towards +y).
    pub angle_rad: f32,
    /// Start point.
    pub start: Point,
    /// Number of waypoints written.
    pub waypoints: usize,
    /// Figures.
    pub stats: PlanStats,
}

/// Why planning failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlanError {
    /// Robot width not a positive finite number.
    InvalidRobotWidth,
    /// [`PlanParams::turn_cost_px_per_rad`] negative or not finite.
    InvalidTurnCost,
    /// [`PlanParams::margin_px`] negative or not finite.
    InvalidMargin,
    /// Robot wider than the map.
    RobotWiderThanMap,
    /// The map has no pixel, or no free pixel.
    EmptyMap,
    /// The map is larger than the workspace.
    MapTooLarge {
        /// Map width.
        width: usize,
        /// Map height.
        height: usize,
        /// Largest width supported.
        max_width: usize,
        /// Largest height supported.
        max_height: usize,
    },
    /// The workspace slices are shorter than the layout.
    WorkspaceTooSmall,
    /// The robot fits nowhere on the map.
    NoRoomForRobot,
    /// The start is outside the map.
    StartOutsideMap,
    /// The start is on an obstacle pixel.
    StartInObstacle,
    /// The start is free, but the robot does not fit there.
    StartTooCloseToObstacle,
    /// A fixed-capacity buffer is full.
    CapacityExceeded(&'static str),
    /// The output slice cannot hold the path.
    OutputFull {
        /// Its capacity.
        capacity: usize,
    },
    /// The visiting order failed.
    Order(OrderError),
    /// The router failed.
    Route(RouteError),
    /// The BCDC baseline failed.
    Bcdc(crate::bcdc::BcdcError),
}

impl fmt::Display for PlanError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlanError::InvalidRobotWidth => write!(f, "robot width must be a positive number of pixels"),
            PlanError::InvalidTurnCost => {
                write!(f, "the turn cost must be a finite number of pixels per radian, at least 0")
            }
            PlanError::InvalidMargin => {
                write!(f, "the safety margin must be a finite number of pixels, at least 0")
            }
            PlanError::RobotWiderThanMap => write!(f, "the robot is wider than the map"),
            PlanError::EmptyMap => write!(f, "the map has no free space"),
            PlanError::MapTooLarge { width, height, max_width, max_height } => write!(
                f,
                "map of {width} x {height} px is larger than the workspace ({max_width} x {max_height} px supported)"
            ),
            PlanError::WorkspaceTooSmall => write!(f, "workspace buffers are smaller than their layout"),
            PlanError::NoRoomForRobot => write!(f, "the robot fits nowhere on the map (no free area wide enough)"),
            PlanError::StartOutsideMap => write!(f, "the start is outside the map"),
            PlanError::StartInObstacle => write!(f, "the start is inside an obstacle"),
            PlanError::StartTooCloseToObstacle => {
                write!(f, "the start is too close to an obstacle: the robot does not fit there")
            }
            PlanError::CapacityExceeded(what) => write!(f, "capacity exceeded: {what}"),
            PlanError::OutputFull { capacity } => write!(f, "the path needs more than {capacity} waypoints"),
            PlanError::Order(e) => write!(f, "visiting order: {e}"),
            PlanError::Route(e) => write!(f, "routing: {e}"),
            PlanError::Bcdc(e) => write!(f, "bcdc: {e}"),
        }
    }
}

impl From<OrderError> for PlanError {
    fn from(e: OrderError) -> Self {
        PlanError::Order(e)
    }
}

impl From<RouteError> for PlanError {
    fn from(e: RouteError) -> Self {
        PlanError::Route(e)
    }
}

/// Cost of a link the router cannot make: large, so the order avoids it, finite.
const UNREACHABLE_COST: f32 = 1.0e7;
/// Heading changes below this (radians) are not turns.
const TURN_EPS: f32 = 0.5 * PI / 180.0;
/// One segment slot in this many holds boundary pieces.
const BORDER_SHARE: usize = 3;
/// Longest boundary piece, in robot widths.
const BORDER_PIECE_WIDTHS: f32 = 2.0;
/// `auto`: orientations scanned by the proxy.
const AUTO_SCAN_STEPS: u32 = 90;
/// `auto`: candidate orientations planned in full.
const AUTO_CANDIDATES: usize = 2;
/// `auto`: candidates built in full (the best by estimate).
const AUTO_FULL_BUILDS: usize = 3;
/// `auto`: maps larger than this many pixels build only the best estimate in full.
const AUTO_LARGE_MAP_PX: usize = 4_000_000;
/// `auto`: candidates closer than this (radians) count as one.
const AUTO_SAME_ANGLE: f32 = 0.75 * PI / 180.0;
/// `auto`: dominant wall directions tried.
const AUTO_WALL_DIRECTIONS: usize = 3;
/// `auto-quick`: dominant wall directions tried.
const AUTO_QUICK_WALL_DIRECTIONS: usize = 2;
/// `auto`: weight of a segment in the proxy, in line spacings (one link per segment).
const AUTO_SEGMENT_WEIGHT: f32 = 1.5;

/// `auto` keeps a beam's lane path for its other completion variants when it takes at most
/// this share of the output (1 / this).
const LANES_COPY_SHARE: usize = 4;

/// Everything one path construction needs.
struct Ctx<'a, 'w> {
    /// The coverable set: free pixels within w/2 of the region (the rest cannot be covered).
    free: BitPlane<'a>,
    region: BitPlane<'a>,
    /// The region with the exact clearance of points and segments: every leg emitted passed
    /// `space.segment_clear`.
    space: Space<'a>,
    cover: BitPlaneMut<'a>,
    router: Router<'a>,
    ext: RowExtents<'a>,
    segs: &'w mut [MainSegment],
    border: &'w [MainSegment],
    visits: &'w mut [Visit],
    order_scratch: &'w mut [u32],
    r: f32,
    b: f32,
    start: Point,
    goal_pct: f32,
    coverable: u64,
    /// Completion may add wall pieces (else only point targets).
    walls: bool,
    /// Lines also on the long walls parallel to the beam ([`Beam::anchored`]).
    anchored: bool,
    /// With wall pieces: also point targets in the first completion round (else every point
    /// target is left to the spurs of the last round).
    first_points: bool,
    /// Some completion round ran out of room for items (sticky).
    capped: bool,
    /// [`PlanParams::turn_cost_px_per_rad`].
    turn_cost: f32,
    /// `auto`'s search: [`Approach::AutoQuick`] builds one orientation, one way.
    quick: bool,
}

/// What a completion round selected: the items are `ctx.segs[n..end]` (wall pieces first, up
/// to `walls_end`, then point targets).
#[derive(Clone, Copy, Debug)]
struct Round {
    end: usize,
    walls_end: usize,
    /// How far it went.
    reached: FirstRound,
    /// It met the goal: nothing was missing, or what it selected gains at least the shortfall
    /// (counted against the path's coverage, each item's gain only what the items before it
    /// left).
    met: bool,
}

/// How far a completion round went.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum FirstRound {
    /// The lanes alone met the coverage goal: nothing was added.
    Nothing,
    /// Wall pieces met the goal: no point target was needed.
    Walls,
    /// Point targets were selected (or would have been, were they allowed).
    Points,
}

/// A built path's figures (the waypoints are in `out`).
#[derive(Clone, Copy, Debug, Default)]
struct Built {
    waypoints: usize,
    length: f32,
    main_segments: u32,
    targets: u32,
    skipped: u32,
    /// The coverage goal is met for certain (the last completion round needed nothing, or its
    /// targets' gains make up the shortfall and every spur was added): no need to measure.
    goal_sure: bool,
}

/// Plans a coverage path over `map` (bit = 1: free pixel), writing the waypoints into `out`.
pub fn plan(
    map: &BitPlane,
    params: &PlanParams,
    ws: &mut Workspace,
    out: &mut [Waypoint],
) -> Result<PlanSummary, PlanError> {
    let (w, h) = (map.width(), map.height());
    let rw = params.robot_width_px;
    if !rw.is_finite() || rw <= 0.0 {
        return Err(PlanError::InvalidRobotWidth);
    }
    let turn_cost = params.turn_cost_px_per_rad;
    if !turn_cost.is_finite() || turn_cost < 0.0 {
        return Err(PlanError::InvalidTurnCost);
    }
    let margin = params.margin_px;
    if !margin.is_finite() || margin < 0.0 {
        return Err(PlanError::InvalidMargin);
    }
    // the clearance radius: every point of the path keeps this far from the obstacles
    let clearance = rw * 0.5 + margin;
    if w == 0 || h == 0 {
        return Err(PlanError::EmptyMap);
    }
    let lay = ws.layout;
    if w > lay.width || h > lay.height {
        return Err(PlanError::MapTooLarge {
            width: w,
            height: h,
            max_width: lay.width,
            max_height: lay.height,
        });
    }
    if 2.0 * clearance > w as f32 || 2.0 * clearance > h as f32 {
        return Err(PlanError::RobotWiderThanMap);
    }
    let pw = plane_words(w, h);
    let (free_w, rest) = ws.words.split_at_mut(lay.plane_words);
    let (region_w, rest) = rest.split_at_mut(lay.plane_words);
    let (cover_w, route_w) = rest.split_at_mut(lay.plane_words);
    let (free_w, region_w, cover_w) = (&mut free_w[..pw], &mut region_w[..pw], &mut cover_w[..pw]);

    // Step A: the map (with the speck filter) and the configuration space.
    free_w.copy_from_slice(&map.words()[..pw]);
    let mut region_m = BitPlaneMut::new(w, h, region_w).ok_or(PlanError::WorkspaceTooSmall)?;
    let specks = {
        let mut free_m =
            BitPlaneMut::new(w, h, &mut *free_w).ok_or(PlanError::WorkspaceTooSmall)?;
        free_m.mask_padding();
        remove_specks(&mut free_m, params.min_obstacle_area_px, &mut region_m)
    };
    let free = BitPlane::new(w, h, &*free_w).ok_or(PlanError::WorkspaceTooSmall)?;
    let free_px = free.count_ones();
    if free_px == 0 {
        return Err(PlanError::EmptyMap);
    }
    // the obstacles as runs: the exact geometry every piece of path is checked against
    let (ext_buf, rest) = ws.ints.split_at_mut(lay.height);
    let (obstacle_index, rest) = rest.split_at_mut(lay.height + 1);
    let (obstacle_runs, order_scratch) = rest.split_at_mut(lay.obstacle_runs);
    let obstacles = Obstacles::build(&free, obstacle_index, obstacle_runs).map_err(|_| {
        PlanError::CapacityExceeded("obstacle runs (map too cluttered for the workspace)")
    })?;
    let mut cs_m = BitPlaneMut::new(w, h, &mut *cover_w).ok_or(PlanError::WorkspaceTooSmall)?;
    if build_cspace(&free, clearance, &mut cs_m) == 0 {
        return Err(PlanError::NoRoomForRobot);
    }
    let regions = find_regions(&cs_m.view(), &mut region_m);
    let seed = match params.start {
        Some(p) => {
            if !(p.x.is_finite() && p.y.is_finite())
                || p.x < 0.0
                || p.y < 0.0
                || p.x >= w as f32
                || p.y >= h as f32
            {
                return Err(PlanError::StartOutsideMap);
            }
            let (x, y) = p.pixel();
            if !free.get(x, y) {
                return Err(PlanError::StartInObstacle);
            }
            if !cs_m.get(x, y) || !obstacles.point_clear(p, clearance) {
                return Err(PlanError::StartTooCloseToObstacle);
            }
            (x, y)
        }
        None => regions.largest.first().map(|r| r.seed).ok_or(PlanError::NoRoomForRobot)?,
    };
    let start = params.start.unwrap_or(Point::pixel_centre(seed.0 as usize, seed.1 as usize));
    extract_region(&cs_m.view(), seed, &mut region_m);
    let region = BitPlane::new(w, h, &*region_w).ok_or(PlanError::WorkspaceTooSmall)?;
    // The c-space is no longer needed: its plane takes the region's robust pixels (those that
    // clear the obstacles by the staircase ripple more than needed), then the free plane turns
    // into the coverable set (free pixels within w/2 of the region, but for what only the
    // ripple's cusps reach), which is all the planner needs of the free pixels from here on;
    // the c-space plane becomes the covered-area scratch.
    let ripple = staircase_ripple(clearance);
    build_cspace(&free, clearance + ripple, &mut cs_m);
    for y in 0..h {
        for (c, r) in cs_m.row_mut(y).iter_mut().zip(region.row(y)) {
            *c &= *r;
        }
    }
    let mut coverable_m = BitPlaneMut::new(w, h, free_w).ok_or(PlanError::WorkspaceTooSmall)?;
    let coverable = coverable_in_place(&mut coverable_m, &region, &cs_m.view(), rw * 0.5, ripple);
    let coverable_plane = BitPlane::new(w, h, &*free_w).ok_or(PlanError::WorkspaceTooSmall)?;
    let mut scratch_m = BitPlaneMut::new(w, h, cover_w).ok_or(PlanError::WorkspaceTooSmall)?;

    let ext = RowExtents::compute(&region, ext_buf);
    let space = Space { region, obstacles, clearance };
    let router = Router::new(w, h, route_w)?;
    // boundary pieces do not depend on the orientation: cut them once, into the segments' tail
    let (segs, border) =
        ws.segments[..lay.segments].split_at_mut(lay.segments - lay.segments / BORDER_SHARE);
    let n_border =
        boundary_pieces(&space.region, &space, &mut scratch_m, BORDER_PIECE_WIDTHS * rw, border);
    let mut ctx = Ctx {
        free: coverable_plane,
        region,
        space,
        cover: scratch_m,
        router,
        ext,
        segs,
        border: &border[..n_border],
        visits: &mut ws.visits[..lay.segments],
        order_scratch,
        r: rw * 0.5,
        b: rw,
        start,
        goal_pct: params.coverage_goal_pct.clamp(0.0, 100.0),
        coverable,
        walls: true,
        anchored: false,
        first_points: true,
        capped: false,
        turn_cost,
        quick: params.approach == Approach::AutoQuick,
    };

    // Step B: orientation.
    let mut prebuilt: Option<Built> = None;
    let angle = match (params.angle_deg, params.approach) {
        (Some(deg), _) => crate::beam::normalize_angle(deg * PI / 180.0),
        (None, Approach::Exhaustive) => exhaustive_search(&ctx.region, &ctx.ext, ctx.b).0,
        (None, Approach::Quadrant) => quadrant_search(&ctx.region, ctx.b).0,
        (None, Approach::Inertia) => inertia_axis(&ctx.region),
        (None, Approach::Auto | Approach::AutoQuick) => {
            let (a, built) = auto_angle(&mut ctx, out)?;
            prebuilt = built;
            a
        }
        (None, Approach::Bcdc | Approach::BcdcBest) => {
            let (a, built) = bcdc_angle(&mut ctx, out, params.approach == Approach::BcdcBest)?;
            prebuilt = built;
            a
        }
    };

    // Steps B (segments) and C (order, auxiliary segments), completion.
    let built = match prebuilt {
        Some(b) => b,
        None if matches!(params.approach, Approach::Bcdc | Approach::BcdcBest) => {
            build_bcdc_path(&mut ctx, angle, out)?
        }
        None => build_path(&mut ctx, angle, out)?,
    };
    let path = &out[..built.waypoints];
    let cov = CoverageCount { covered: cover_path(&mut ctx, path), coverable: ctx.coverable };
    let mut stats = path_stats(path);
    stats.coverage_pct = cov.percent();
    stats.covered_px = cov.covered as u32;
    stats.coverable_px = cov.coverable as u32;
    stats.free_px = free_px as u32;
    stats.unreachable_px = (free_px - cov.coverable.min(free_px)) as u32;
    stats.regions = regions.count;
    stats.main_segments = built.main_segments;
    stats.extra_targets = built.targets;
    stats.skipped = built.skipped;
    stats.specks_removed = specks;
    let goal = f64::from(ctx.goal_pct) / 100.0;
    stats.completion_capped =
        ctx.capped && (cov.covered as f64) < cov.coverable as f64 * goal - 0.5;
    Ok(PlanSummary {
        approach: params.approach,
        angle_rad: angle,
        start,
        waypoints: built.waypoints,
        stats,
    })
}

/// Lengths and turns of a path.
fn path_stats(path: &[Waypoint]) -> PlanStats {
    let mut s = PlanStats::default();
    let mut heading: Option<f32> = None;
    for pair in path.windows(2) {
        let (a, b) = (pair[0].p, pair[1].p);
        let d = a.dist(b);
        if d < 1e-4 {
            continue;
        }
        s.length_px += d;
        match pair[1].leg {
            LegKind::Main => s.main_length_px += d,
            LegKind::Auxiliary => s.aux_length_px += d,
        }
        let hd = libm::atan2f(b.y - a.y, b.x - a.x);
        if let Some(prev) = heading {
            let mut dh = hd - prev;
            while dh > PI {
                dh -= 2.0 * PI;
            }
            while dh < -PI {
                dh += 2.0 * PI;
            }
            if libm::fabsf(dh) > TURN_EPS {
                s.turns += 1;
                s.turning_rad += libm::fabsf(dh);
            }
        }
        heading = Some(hd);
    }
    s
}

/// `auto`: collect candidate orientations (the main wall directions, the inertia axis, the best
/// local minima of a cheap proxy: `Gamma` plus a link per segment), rank them by an estimate of
/// the complete path, build the best few in full and keep the shortest. Returns the angle and,
/// when the last full build is the winner, its figures (its path is still in `out`).
fn auto_angle(ctx: &mut Ctx, out: &mut [Waypoint]) -> Result<(f32, Option<Built>), PlanError> {
    let mut cands: heapless::Vec<(f32, f32), 16> = heapless::Vec::new();
    let push = |cands: &mut heapless::Vec<(f32, f32), 16>, a: f32| {
        let a = crate::beam::normalize_angle(a);
        let close = |b: f32| {
            let d = libm::fabsf(a - b);
            d.min(PI - d) < AUTO_SAME_ANGLE
        };
        if !cands.iter().any(|&(_, b)| close(b)) {
            let _ = cands.push((0.0, a));
        }
    };
    // lanes parallel to the main walls meet the fewest walls obliquely
    let mut dirs = [0f32; AUTO_WALL_DIRECTIONS];
    let nd = wall_directions(&ctx.region, &mut dirs);
    // quick: the two main wall directions (the third has rarely won)
    let nd = if ctx.quick { nd.min(AUTO_QUICK_WALL_DIRECTIONS) } else { nd };
    for &d in &dirs[..nd] {
        push(&mut cands, d);
    }
    push(&mut cands, inertia_axis(&ctx.region));
    let quick = ctx.quick;
    if !quick {
        proxy_minima(ctx, &mut cands, push);
    }
    for c in cands.iter_mut() {
        c.0 = estimate_path(ctx, c.1, out)?;
    }
    cands.sort_unstable_by(|x, y| x.0.total_cmp(&y.0));
    // large maps: one orientation built in full keeps them within seconds
    let full = if quick || ctx.region.width() * ctx.region.height() > AUTO_LARGE_MAP_PX {
        1
    } else {
        AUTO_FULL_BUILDS
    };
    let cands = &cands[..cands.len().min(full)];
    // the best path so far is kept in the second half of `out` (no rebuild of the winner);
    // a path that needs more than half builds again with all of it
    let half = out.len() / 2;
    let (work, keep) = out.split_at_mut(half);
    match full_builds(ctx, cands, work, Some(keep)) {
        Ok((angle, Some(built))) => {
            out.copy_within(half..half + built.waypoints, 0);
            Ok((angle, Some(built)))
        }
        Err(PlanError::OutputFull { .. }) | Ok((_, None)) => full_builds(ctx, cands, out, None),
        Err(e) => Err(e),
    }
}

/// `auto`'s candidates from the proxy: the best local minima of `Gamma` plus a link per
/// segment over [`AUTO_SCAN_STEPS`] orientations.
fn proxy_minima(
    ctx: &Ctx,
    cands: &mut heapless::Vec<(f32, f32), 16>,
    push: impl Fn(&mut heapless::Vec<(f32, f32), 16>, f32),
) {
    let mut proxy = [0f32; AUTO_SCAN_STEPS as usize];
    for (i, p) in proxy.iter_mut().enumerate() {
        let a = PI * i as f32 / AUTO_SCAN_STEPS as f32;
        let beam = Beam::new(&ctx.ext, a, lane_spacing(ctx.b));
        let c = beam_cost(&ctx.region, &ctx.ext, &beam, 2.0);
        *p = c.gamma + AUTO_SEGMENT_WEIGHT * c.segments as f32 * beam.spacing;
    }
    // local minima of the circular proxy, best first
    let n = proxy.len();
    let mut minima: heapless::Vec<(f32, f32), 8> = heapless::Vec::new();
    for i in 0..n {
        let (l, r) = (proxy[(i + n - 1) % n], proxy[(i + 1) % n]);
        if proxy[i] <= l && proxy[i] < r {
            let a = PI * i as f32 / AUTO_SCAN_STEPS as f32;
            if minima.is_full() {
                minima.sort_unstable_by(|x, y| x.0.total_cmp(&y.0));
                if minima[minima.len() - 1].0 <= proxy[i] {
                    continue;
                }
                minima.pop();
            }
            let _ = minima.push((proxy[i], a));
        }
    }
    minima.sort_unstable_by(|x, y| x.0.total_cmp(&y.0));
    for &(_, a) in minima.iter().take(AUTO_CANDIDATES) {
        push(cands, a);
    }
}

/// `auto`'s complete builds, in two stages. First, for each orientation of `cands`, the uniform
/// and (where it differs) the wall-anchored beam, its lanes ordered and completed with point
/// targets (the variant that wins most often). Then the two beams that came out best are
/// completed the two other ways (wall pieces and point targets; wall pieces first and every
/// point target as a spur), their lanes' order kept from the first stage. Leaves `ctx` set to
/// the best build's variant and returns its angle and, if its path is at hand, its figures:
/// with `keep`, the best path is copied there as it is found; without, only when the best build
/// was the last one (its path is still in `out`).
fn full_builds(
    ctx: &mut Ctx,
    cands: &[(f32, f32)],
    out: &mut [Waypoint],
    mut keep: Option<&mut [Waypoint]>,
) -> Result<(f32, Option<Built>), PlanError> {
    let mut pick = Pick { best: None, best_built: None, last: None };
    // the beams of the second stage, best first by their first-stage score
    let mut finalists: heapless::Vec<Finalist, AUTO_MAX_BEAMS> = heapless::Vec::new();
    // pricing turns, the winners are less often among the best with point targets: then every
    // beam is completed all three ways
    let wanted = if ctx.turn_cost > 0.0 { AUTO_MAX_BEAMS } else { AUTO_FINALISTS };
    // the finalists' lanes' orders live in the free tail of the visits buffer, a slot each
    // (and one for the beam being built)
    let slot_len = (ctx.visits.len() - ctx.segs.len()) / (wanted + 1);
    for &(_, a) in cands {
        for anchored in [false, true] {
            if anchored && (ctx.quick || !anchors_differ(ctx, a)) {
                continue; // the anchored beam is the uniform one
            }
            ctx.anchored = anchored;
            let (lanes_built, n_main) = lanes(ctx, a, OrderEffort::Full, out)?;
            // lanes already as long as the best complete path: completion only adds to them
            // (the re-order with the completion items starts from the lanes' searched order
            // and has never been seen to recover more than the items cost)
            let lanes_score = path_score(ctx, &lanes_built, out);
            if pick.best.is_some_and(|(s, _, _)| lanes_score >= s) {
                continue;
            }
            // the lanes' order, for the second stage: into a free slot of the visits tail
            let slot = if ctx.quick { None } else { free_slot(&finalists) };
            let slot_at = slot.map(|k| ctx.segs.len() + k * slot_len);
            if let Some(at) = slot_at.filter(|_| n_main <= slot_len) {
                let (head, tail) = ctx.visits.split_at_mut(at);
                tail[..n_main].copy_from_slice(&head[..n_main]);
            }
            (ctx.walls, ctx.first_points) = (false, true);
            let (built, first) = finish(ctx, n_main, lanes_built, out)?;
            let round = first.reached;
            let score = pick.consider(ctx, built, out, &mut keep, a, (false, anchored, true))?;
            if ctx.quick {
                continue;
            }
            // a finalist? (its lanes are cut again in the second stage, the same as every step
            // is deterministic, and ordered as kept, or again if they did not fit a slot)
            let kept = slot.filter(|_| n_main <= slot_len);
            let rank = finalists.iter().position(|f| score < f.score).unwrap_or(finalists.len());
            if rank < wanted {
                if finalists.len() == wanted {
                    finalists.pop();
                }
                let f = Finalist { score, angle: a, anchored, round, n_main, slot: kept };
                let _ = finalists.insert(rank, f);
            }
        }
    }
    for f in finalists.clone() {
        if f.round == FirstRound::Nothing {
            continue; // nothing to complete: the other variants are the same build
        }
        ctx.anchored = f.anchored;
        let (lanes_built, n_main) = match f.slot {
            Some(k) => {
                let n_main = cut_lanes(ctx, f.angle)?;
                let at = ctx.segs.len() + k * slot_len;
                ctx.visits.copy_within(at..at + n_main, 0);
                (emit(ctx, n_main, out)?, n_main)
            }
            None => lanes(ctx, f.angle, OrderEffort::Full, out)?,
        };
        debug_assert_eq!(n_main, f.n_main);
        // the lanes' order is the same for both variants: kept in the slot no finalist holds,
        // and their path at the end of `out`
        let spare = ctx.segs.len() + free_slot(&finalists).unwrap_or(wanted) * slot_len;
        let saved = n_main <= slot_len;
        if saved {
            let (head, tail) = ctx.visits.split_at_mut(spare);
            tail[..n_main].copy_from_slice(&head[..n_main]);
        }
        let lanes_len = lanes_built.waypoints;
        let kept_lanes = saved && lanes_len <= out.len() / LANES_COPY_SHARE;
        let (out, lanes_copy) = if kept_lanes {
            let at = out.len() - lanes_len;
            out.copy_within(..lanes_len, at);
            out.split_at_mut(at)
        } else {
            (&mut *out, &mut [][..])
        };
        (ctx.walls, ctx.first_points) = (true, true);
        let (built, first) = finish(ctx, n_main, lanes_built, out)?;
        pick.consider(ctx, built, out, &mut keep, f.angle, (true, f.anchored, true))?;
        if first.reached == FirstRound::Walls {
            continue; // walls alone met the goal: the spur variant is the same build
        }
        (ctx.walls, ctx.first_points) = (true, false);
        let built = if saved {
            let (head, tail) = ctx.visits.split_at_mut(spare);
            head[..n_main].copy_from_slice(&tail[..n_main]);
            let lanes_built = if kept_lanes {
                out[..lanes_len].copy_from_slice(lanes_copy);
                lanes_built
            } else {
                emit(ctx, n_main, out)?
            };
            // its first round is the previous variant's up to the wall pieces, which are still
            // in `ctx.segs[n_main..first.walls_end]` (the point targets went after them)
            finish_from(ctx, n_main, first.walls_end, lanes_built, out)?
        } else {
            build_path(ctx, f.angle, out)?
        };
        pick.consider(ctx, built, out, &mut keep, f.angle, (true, f.anchored, false))?;
    }
    let (angle, v) = pick.best.map_or((0.0, (true, false, true)), |b| (b.1, b.2));
    (ctx.walls, ctx.anchored, ctx.first_points) = v;
    let built = if keep.is_some() {
        pick.best_built
    } else {
        pick.last.and_then(|(a, lv, b)| (a == angle && lv == v).then_some(b))
    };
    Ok((angle, built))
}

/// Beams that `auto` completes in all three ways.
const AUTO_FINALISTS: usize = 2;
/// Most beams `auto` builds: both beams of each orientation built in full.
const AUTO_MAX_BEAMS: usize = 2 * AUTO_FULL_BUILDS;

/// A beam of `auto`'s first stage that made the second.
#[derive(Clone, Copy, Debug)]
struct Finalist {
    /// Its score with point-target completion.
    score: f32,
    angle: f32,
    anchored: bool,
    /// What that completion's first round came to.
    round: FirstRound,
    n_main: usize,
    /// Slot of the visits tail holding its lanes' order (`None`: did not fit).
    slot: Option<usize>,
}

/// A slot of the visits tail no finalist holds (there is one more than finalists).
fn free_slot(finalists: &[Finalist]) -> Option<usize> {
    (0..=finalists.len()).find(|&k| finalists.iter().all(|f| f.slot != Some(k)))
}

/// A build's variant: (wall pieces, anchored beam, point targets in the first round).
type Variant = (bool, bool, bool);

/// The best of `auto`'s complete builds so far.
struct Pick {
    best: Option<(f32, f32, Variant)>,
    best_built: Option<Built>,
    last: Option<(f32, Variant, Built)>,
}

impl Pick {
    /// Scores the build just made (its path in `out`), keeps it if best; returns its score.
    fn consider(
        &mut self,
        ctx: &mut Ctx,
        built: Built,
        out: &[Waypoint],
        keep: &mut Option<&mut [Waypoint]>,
        a: f32,
        v: Variant,
    ) -> Result<f32, PlanError> {
        let met = built.goal_sure || goal_met(ctx, &out[..built.waypoints]);
        let short = if met { 0.0 } else { UNREACHABLE_COST };
        let score = path_score(ctx, &built, out) + short;
        if self.best.is_none_or(|(s, _, _)| score < s) {
            self.best = Some((score, a, v));
            if let Some(keep) = keep.as_deref_mut() {
                let n = built.waypoints;
                if n > keep.len() {
                    return Err(PlanError::OutputFull { capacity: keep.len() });
                }
                keep[..n].copy_from_slice(&out[..n]);
                self.best_built = Some(built);
            }
        }
        self.last = Some((a, v, built));
        Ok(score)
    }
}

/// What complete paths are compared by: the length, plus the turning at
/// [`PlanParams::turn_cost_px_per_rad`], plus [`UNREACHABLE_COST`] per skipped segment.
fn path_score(ctx: &Ctx, built: &Built, out: &[Waypoint]) -> f32 {
    let turning = if ctx.turn_cost > 0.0 {
        ctx.turn_cost * path_stats(&out[..built.waypoints]).turning_rad
    } else {
        0.0
    };
    built.length + turning + UNREACHABLE_COST * built.skipped as f32
}

/// `true` if the wall-anchored beam at `angle` differs from the uniform one.
fn anchors_differ(ctx: &mut Ctx, angle: f32) -> bool {
    Beam::anchored(&ctx.region, &ctx.ext, angle, lane_spacing(ctx.b), ctx.order_scratch).pieces > 0
}

/// Draws what `path` covers into `ctx.cover` (cleared first) and counts the covered coverable
/// pixels.
fn cover_path(ctx: &mut Ctx, path: &[Waypoint]) -> u64 {
    ctx.cover.clear();
    rasterize_path(&mut ctx.cover, path.iter().map(|w| w.p), ctx.r);
    covered_free(&ctx.free, &ctx.cover.view())
}

/// `true` if `path` covers the coverage goal (rasterises into `ctx.cover`).
fn goal_met(ctx: &mut Ctx, path: &[Waypoint]) -> bool {
    let covered = cover_path(ctx, path);
    covered as f64 >= ctx.coverable as f64 * f64::from(ctx.goal_pct) / 100.0 - 0.5
}

/// Builds the path for one orientation: main segments, order, routes, completion, re-order,
/// and a last completion round as spurs so that nothing the earlier rounds counted is lost.
fn build_path(ctx: &mut Ctx, angle: f32, out: &mut [Waypoint]) -> Result<Built, PlanError> {
    let (built, n_main) = lanes(ctx, angle, OrderEffort::Full, out)?;
    Ok(finish(ctx, n_main, built, out)?.0)
}

/// Everything after the lanes (`ctx.segs[..n_main]` in the order `ctx.visits[..n_main]`, their
/// path `lanes` in `out`): the first completion round, the re-order with its items, the path,
/// the spurs.
fn finish(
    ctx: &mut Ctx,
    n_main: usize,
    lanes: Built,
    out: &mut [Waypoint],
) -> Result<(Built, Round), PlanError> {
    let first = add_completion_targets(ctx, n_main, n_main, &out[..lanes.waypoints], ctx.walls)?;
    Ok((finish_from(ctx, n_main, first.end, lanes, out)?, first))
}

/// [`finish`] after its first completion round, whose items are `ctx.segs[n_main..n]`.
fn finish_from(
    ctx: &mut Ctx,
    n_main: usize,
    n: usize,
    lanes: Built,
    out: &mut [Waypoint],
) -> Result<Built, PlanError> {
    let mut built = if n > n_main {
        insert_targets(ctx, n_main, n);
        {
            let segs = &ctx.segs[..n];
            let visits = &mut ctx.visits[..n];
            let router = &mut ctx.router;
            let space = &ctx.space;
            let w = ctx.b;
            let mut cost = |p: Point, q: Point| link_cost(router, space, w, p, q);
            improve_order(segs, ctx.start, &mut cost, ctx.order_scratch, visits)?;
        }
        emit(ctx, n, out)?
    } else {
        lanes
    };
    let n2 = spur_round(ctx, n_main, n, &mut built, out)?;
    built.main_segments = n_main as u32;
    built.targets = (n2 - n_main) as u32;
    Ok(built)
}

/// The last completion round: the re-order changed the links, and with them what they covered,
/// so what is still missing is added as out-and-back spurs, which keep every leg already there.
fn spur_round(
    ctx: &mut Ctx,
    n_main: usize,
    n: usize,
    built: &mut Built,
    out: &mut [Waypoint],
) -> Result<usize, PlanError> {
    let round = add_completion_targets(ctx, n_main, n, &out[..built.waypoints], false)?;
    let n2 = round.end;
    // each spur ends on its target, so it covers at least the target's disc: with every spur
    // added, the path covers what the round counted on
    built.goal_sure = round.met;
    for t in n..n2 {
        let target = ctx.segs[t].a;
        match add_spur(ctx, out, built.waypoints, target)? {
            Some((len, extra)) => {
                built.waypoints = len;
                built.length += extra;
            }
            None => {
                built.skipped += 1;
                built.goal_sure = false;
            }
        }
    }
    Ok(n2)
}

/// Main segments of the beam at `angle` (uniform or anchored as `ctx.anchored` says), their
/// order (into `ctx.visits`) and path (into `out`). Returns the path's figures and the number of
/// main segments.
fn lanes(
    ctx: &mut Ctx,
    angle: f32,
    effort: OrderEffort,
    out: &mut [Waypoint],
) -> Result<(Built, usize), PlanError> {
    let n_main = cut_lanes(ctx, angle)?;
    let built = order_and_emit(ctx, n_main, effort, out)?;
    Ok((built, n_main))
}

/// The main segments of the beam at `angle` (uniform or anchored as `ctx.anchored` says) into
/// `ctx.segs`; returns their number.
fn cut_lanes(ctx: &mut Ctx, angle: f32) -> Result<usize, PlanError> {
    let beam = if ctx.anchored {
        Beam::anchored(&ctx.region, &ctx.ext, angle, lane_spacing(ctx.b), ctx.order_scratch)
    } else {
        Beam::new(&ctx.ext, angle, lane_spacing(ctx.b))
    };
    cut_main_segments(&ctx.space, &ctx.ext, &beam, ctx.segs).map_err(|_| {
        PlanError::CapacityExceeded("main segments (map too fragmented for the workspace)")
    })
}

/// Cheap estimate of the path length at one orientation, for comparing orientations: the lanes'
/// tour (ordered without the iterated local searches) plus the length of the wall pieces and the
/// detours to the point targets that the first completion round selects (no re-order).
fn estimate_path(ctx: &mut Ctx, angle: f32, out: &mut [Waypoint]) -> Result<f32, PlanError> {
    let (built, n_main) = lanes(ctx, angle, OrderEffort::Quick, out)?;
    let n = add_completion_targets(ctx, n_main, n_main, &out[..built.waypoints], ctx.walls)?.end;
    let path = &out[..built.waypoints];
    let index = index_path(&ctx.free, path, ctx.order_scratch);
    let mut extra = 0.0;
    for s in &ctx.segs[n_main..n] {
        extra += if s.line == WALL_LINE {
            s.length()
        } else {
            2.0 * nearest_indexed(&index, path, s.a, 1).0
        };
    }
    Ok(built.length + extra + UNREACHABLE_COST * built.skipped as f32)
}

/// Lane spacing for robot width `w`: a quarter pixel under `w`, so the pixel centres midway
/// between two lanes are within `w / 2` of one of them despite rounding.
fn lane_spacing(w: f32) -> f32 {
    (w - 0.25).max(w * 0.5)
}

/// Adds an out-and-back detour to `target` from the nearest point of the path `out[..len]`.
/// Returns the new length and the added distance, or `None` if the router cannot reach it.
fn add_spur(
    ctx: &mut Ctx,
    out: &mut [Waypoint],
    len: usize,
    target: Point,
) -> Result<Option<(usize, f32)>, PlanError> {
    if len == 0 {
        return Ok(None);
    }
    let best = nearest_on_path(&out[..len], target);
    let (_, i, p) = best;
    let mut route = RoutePath::new();
    let dist = match ctx.router.route(&ctx.space, p, target, &mut route) {
        Ok(d) => d,
        Err(_) => return Ok(None),
    };
    // new points: p, route[1..], reversed route[..len-1] (back to p)
    let k = route.len();
    let leg = if i < len { out[i].leg } else { LegKind::Auxiliary };
    let add = 1 + (k - 1) + (k - 1);
    if len + add > out.len() {
        return Err(PlanError::OutputFull { capacity: out.len() });
    }
    out.copy_within(i..len, i + add);
    let mut j = i;
    out[j] = Waypoint { p, leg };
    j += 1;
    for &q in route.iter().skip(1) {
        out[j] = Waypoint { p: q, leg: LegKind::Auxiliary };
        j += 1;
    }
    for &q in route.iter().rev().skip(1) {
        out[j] = Waypoint { p: q, leg: LegKind::Auxiliary };
        j += 1;
    }
    Ok(Some((len + add, 2.0 * dist)))
}

/// The BCDC baseline for one sweep direction: cells, cell order and lanes from
/// [`crate::bcdc`], routed and completed like ISOC (targets inserted into the fixed order).
fn build_bcdc_path(ctx: &mut Ctx, angle: f32, out: &mut [Waypoint]) -> Result<Built, PlanError> {
    let n_main = {
        let router = &mut ctx.router;
        let space = &ctx.space;
        let mut cost =
            |p: Point, q: Point| router.distance(space, p, q).unwrap_or(UNREACHABLE_COST);
        crate::bcdc::bcdc_order(
            &ctx.space,
            &ctx.ext,
            ctx.b,
            angle,
            ctx.start,
            ctx.segs,
            ctx.visits,
            ctx.order_scratch,
            &mut cost,
        )
        .map_err(PlanError::Bcdc)?
        .segments
    };
    let built = emit(ctx, n_main, out)?;
    let n = add_completion_targets(ctx, n_main, n_main, &out[..built.waypoints], false)?.end;
    let mut built = if n > n_main {
        insert_targets(ctx, n_main, n);
        emit(ctx, n, out)?
    } else {
        built
    };
    let n2 = spur_round(ctx, n_main, n, &mut built, out)?;
    built.main_segments = n_main as u32;
    built.targets = (n2 - n_main) as u32;
    Ok(built)
}

/// BCDC sweep direction: the better of the two axes (the paper's BCDC sweeps along an axis),
/// or of four directions for [`Approach::BcdcBest`]. Returns the angle and, when the last build
/// is the winner, its figures (its path is still in `out`).
fn bcdc_angle(
    ctx: &mut Ctx,
    out: &mut [Waypoint],
    four: bool,
) -> Result<(f32, Option<Built>), PlanError> {
    let angles = [PI / 2.0, 0.0, PI / 4.0, 3.0 * PI / 4.0];
    let tried = if four { &angles[..] } else { &angles[..2] };
    let mut best: Option<(f32, f32)> = None;
    let mut last: Option<(f32, Built)> = None;
    for &a in tried {
        let built = build_bcdc_path(ctx, a, out)?;
        let score = path_score(ctx, &built, out);
        if best.is_none_or(|(s, _)| score < s) {
            best = Some((score, a));
        }
        last = Some((a, built));
    }
    let angle = best.map_or(PI / 2.0, |b| b.1);
    Ok((angle, last.and_then(|(a, b)| (a == angle).then_some(b))))
}

/// Completion: rasterises `path`, then adds what covers the rest until the coverage goal is
/// met, best gain per length first: wall pieces (if `walls`: the border between the ends of
/// main segments on neighbouring lines, `ctx.segs[..n_main]`) and point targets. Appends them
/// to `ctx.segs` after the first `n`.
fn add_completion_targets(
    ctx: &mut Ctx,
    n_main: usize,
    n: usize,
    path: &[Waypoint],
    walls: bool,
) -> Result<Round, PlanError> {
    // covered coverable pixels (a path point off a pixel centre can also reach a few free
    // pixels no centre reaches: those do not count)
    let covered = cover_path(ctx, path);
    let allowed = (ctx.coverable as f64 * (1.0 - f64::from(ctx.goal_pct) / 100.0)) as u64;
    let missing = ctx.coverable.saturating_sub(covered);
    if missing <= allowed {
        return Ok(Round { end: n, walls_end: n, reached: FirstRound::Nothing, met: true });
    }
    let mut need = missing - allowed;
    let n = if walls { add_wall_pieces(ctx, n_main, n, path, &mut need) } else { n };
    let reached = if need == 0 { FirstRound::Walls } else { FirstRound::Points };
    let walls_round = Round { end: n, walls_end: n, reached, met: need == 0 };
    if need == 0 || (walls && !ctx.first_points) {
        return Ok(walls_round);
    }
    // candidates into segs[n..], their gains into the order scratch (free at this point)
    let cap = (ctx.segs.len() - n).min(ctx.order_scratch.len() / 4);
    let mut hint = 1usize;
    let mut m = 0usize;
    {
        let segs = &mut ctx.segs[n..n + cap];
        let (gains, rest) = ctx.order_scratch.split_at_mut(cap);
        let (costs, index_words) = rest.split_at_mut(cap);
        let index = index_path(&ctx.free, path, index_words);
        let capped = &mut ctx.capped;
        completion_targets(&ctx.free, &ctx.region, &mut ctx.cover, ctx.r, |p, g| {
            if m >= cap {
                *capped = true;
                return false;
            }
            segs[m] = MainSegment { a: p, b: p, line: TARGET_LINE };
            gains[m] = g;
            // detour estimate: out and back from the nearest point of the path
            let near = nearest_indexed(&index, path, p, hint);
            hint = near.1;
            let d = near.0;
            costs[m] = (2.0 * d + 1.0).to_bits();
            m += 1;
            true
        });
    }
    // best gain per length first, until the goal is met
    let mut got = 0u64;
    let mut kept = 0usize;
    while got < need && kept < m {
        let (gains, costs) = ctx.order_scratch.split_at_mut(cap);
        let mut best = (f32::MIN, kept);
        for i in kept..m {
            let ratio = gains[i] as f32 / f32::from_bits(costs[i]);
            if ratio > best.0 {
                best = (ratio, i);
            }
        }
        let i = best.1;
        got += u64::from(gains[i]);
        gains.swap(kept, i);
        costs.swap(kept, i);
        ctx.segs.swap(n + kept, n + i);
        kept += 1;
    }
    Ok(Round { end: n + kept, met: got >= need, ..walls_round })
}

/// Wall pieces with a gain below this many pixels are not worth a pass.
const MIN_WALL_GAIN: u32 = 4;
/// Longest wall piece, in line spacings.
const MAX_WALL_PIECE: f32 = 3.0;

/// Greedy (lazy) selection of wall pieces by uncovered pixels gained per pixel driven, until
/// `need` pixels are gained or no piece gains enough. Candidates join the same-side ends of main
/// segments on neighbouring lines when the straight piece between them is collision-free.
fn add_wall_pieces(
    ctx: &mut Ctx,
    n_main: usize,
    n: usize,
    path: &[Waypoint],
    need: &mut u64,
) -> usize {
    let cap = ctx.segs.len();
    let limit = MAX_WALL_PIECE * lane_spacing(ctx.b);
    let mut m = n;
    let mut i = 0;
    while i < n_main {
        let line = ctx.segs[i].line;
        let mut j = i;
        while j < n_main && ctx.segs[j].line == line {
            j += 1;
        }
        let mut k = j;
        while k < n_main && ctx.segs[k].line == line + 1 {
            k += 1;
        }
        for s in i..j {
            for t in j..k {
                let (p, q) = (ctx.segs[s], ctx.segs[t]);
                for (e1, e2) in [(p.a, q.a), (p.b, q.b)] {
                    let d = e1.dist(e2);
                    if d > 0.5 && d <= limit && m < cap {
                        if let Some((a, b)) = shift_clear(&ctx.space, e1, e2) {
                            ctx.segs[m] = MainSegment { a, b, line: WALL_LINE };
                            m += 1;
                        }
                    }
                }
            }
        }
        i = j;
    }
    let lane_pieces = m;
    for &piece in ctx.border {
        if m >= cap {
            break;
        }
        ctx.segs[m] = piece;
        m += 1;
    }
    if m >= cap {
        ctx.capped = true;
    }
    // lazy greedy: cached gains only shrink as coverage grows; the cost of a piece is its
    // length plus the way to and from the path (zero for the lane-end pieces)
    // gains in the order scratch's first `count` words, costs in the next `count`
    let count = (m - n).min(ctx.order_scratch.len() / 4);
    {
        let (head, index_words) = ctx.order_scratch.split_at_mut(2 * count);
        let index = index_path(&ctx.free, path, index_words);
        for c in 0..count {
            let s = ctx.segs[n + c];
            head[c] = count_uncovered_capsule(&ctx.free, &ctx.cover, s.a, s.b, ctx.r);
            let approach = if n + c < lane_pieces {
                0.0
            } else {
                nearest_indexed(&index, path, s.a, 1).0 + nearest_indexed(&index, path, s.b, 1).0
            };
            head[count + c] = (s.length() + approach + 1.0).to_bits();
        }
    }
    let mut kept = 0usize;
    while *need > 0 && kept < count {
        let ratio = |ctx: &Ctx, c: usize| {
            ctx.order_scratch[c] as f32 / f32::from_bits(ctx.order_scratch[count + c])
        };
        let mut best = kept;
        for c in kept + 1..count {
            if ratio(ctx, c) > ratio(ctx, best) {
                best = c;
            }
        }
        let s = ctx.segs[n + best];
        let g = count_uncovered_capsule(&ctx.free, &ctx.cover, s.a, s.b, ctx.r);
        ctx.order_scratch[best] = g;
        if g < MIN_WALL_GAIN {
            // re-evaluated below the bar; is it still the best? if so nothing is worth it
            let still_best = (kept..count).all(|c| c == best || ratio(ctx, c) <= ratio(ctx, best));
            if still_best {
                break;
            }
            continue;
        }
        let still_best =
            (kept..count).all(|c| c == best || ratio(ctx, c) <= ratio(ctx, best) + 1e-6);
        if !still_best {
            continue;
        }
        rasterize_path(&mut ctx.cover, [s.a, s.b].into_iter(), ctx.r);
        *need = need.saturating_sub(u64::from(g));
        ctx.segs.swap(n + kept, n + best);
        ctx.order_scratch.swap(kept, best);
        ctx.order_scratch.swap(count + kept, count + best);
        kept += 1;
    }
    n + kept
}

/// Distance from `p` to the nearest point of the polyline, and that point's leg index (the
/// leg ending at waypoint `i`) and position.
fn nearest_on_path(path: &[Waypoint], p: Point) -> (f32, usize, Point) {
    nearest_scan(path.len(), |i| path[i].p, p, 1)
}

/// The nearest-point index of `path` over the map of `plane`, in `scratch` (`None`: too short
/// a path, or too little scratch).
fn index_path<'s>(
    plane: &BitPlane,
    path: &[Waypoint],
    scratch: &'s mut [u32],
) -> Option<PathIndex<'s>> {
    PathIndex::build(path.len(), |i| path[i].p, plane.width(), plane.height(), scratch)
}

/// [`nearest_on_path`] from an index of `path` if there is one, trying leg `hint` first.
fn nearest_indexed(
    index: &Option<PathIndex>,
    path: &[Waypoint],
    p: Point,
    hint: usize,
) -> (f32, usize, Point) {
    match index {
        Some(ix) => ix.nearest(|i| path[i].p, p, hint),
        None => nearest_scan(path.len(), |i| path[i].p, p, hint),
    }
}

/// Orders `ctx.segs[..n]` (the TSP-like order of Step C) and writes the path.
fn order_and_emit(
    ctx: &mut Ctx,
    n: usize,
    effort: OrderEffort,
    out: &mut [Waypoint],
) -> Result<Built, PlanError> {
    {
        let segs = &ctx.segs[..n];
        let visits = &mut ctx.visits[..n];
        let router = &mut ctx.router;
        let space = &ctx.space;
        let w = ctx.b;
        let mut cost = |p: Point, q: Point| link_cost(router, space, w, p, q);
        let order = match effort {
            OrderEffort::Full => order_segments,
            OrderEffort::Quick => crate::tour::order_segments_quick,
        };
        order(segs, ctx.start, &mut cost, ctx.order_scratch, visits)?;
    }
    emit(ctx, n, out)
}

/// How hard the lanes' order is searched: in full, or without the iterated local searches (for
/// the orientation estimates).
#[derive(Clone, Copy)]
enum OrderEffort {
    Full,
    Quick,
}

/// Links longer than this many robot widths that are not in line of sight are estimated, not
/// routed, while ordering (the order asks for many; a grid search each would dominate the
/// planning time).
const ROUTE_EXACT_WIDTHS: f32 = 0.0;
/// Estimate of a long blocked link: its straight length times this.
const DETOUR_FACTOR: f32 = 1.4;

/// Length of the auxiliary segment `p`-`q` as the order sees it: exact when in line of sight or
/// short, estimated when long and blocked.
fn link_cost(router: &mut Router, space: &Space, w: f32, p: Point, q: Point) -> f32 {
    let d = p.dist(q);
    if space.segment_clear(p, q) {
        return d;
    }
    if d > ROUTE_EXACT_WIDTHS * w {
        return d * DETOUR_FACTOR;
    }
    router.distance(space, p, q).unwrap_or(UNREACHABLE_COST)
}

/// Inserts the segments `ctx.segs[n_old..n]` (completion items) into the order
/// `ctx.visits[..n_old]`, each at its cheapest position and orientation (Euclidean estimate of
/// the links it replaces and adds).
fn insert_targets(ctx: &mut Ctx, n_old: usize, n: usize) {
    let segs = &ctx.segs[..n];
    let visits = &mut ctx.visits[..n];
    let ends = |v: Visit| {
        let s = segs[v.segment as usize];
        if v.reversed {
            (s.b, s.a)
        } else {
            (s.a, s.b)
        }
    };
    for (t, &s) in segs.iter().enumerate().skip(n_old) {
        // position i: insert before visits[i] (i == len: append)
        let len = t;
        let mut best = (f32::MAX, len, false);
        let mut prev_exit = ctx.start;
        #[allow(clippy::needless_range_loop)] // i == len is the append position
        for i in 0..=len {
            let next_entry = if i < len { Some(ends(visits[i]).0) } else { None };
            for (rev, (e, x)) in [(false, (s.a, s.b)), (true, (s.b, s.a))] {
                let add =
                    prev_exit.dist(e) + next_entry.map_or(0.0, |q| x.dist(q) - prev_exit.dist(q));
                if add < best.0 {
                    best = (add, i, rev);
                }
            }
            if i < len {
                prev_exit = ends(visits[i]).1;
            }
        }
        let (_, pos, rev) = best;
        visits.copy_within(pos..len, pos + 1);
        visits[pos] = Visit { segment: t as u32, reversed: rev };
    }
}

/// Writes the path of the order `ctx.visits[..n]`: start, then for each visit the auxiliary
/// route to its entry and the main segment to its exit.
fn emit(ctx: &mut Ctx, n: usize, out: &mut [Waypoint]) -> Result<Built, PlanError> {
    let segs = &ctx.segs[..n];
    let visits = &ctx.visits[..n];
    let mut len = 0usize;
    let cap = out.len();
    let mut push = |out: &mut [Waypoint], p: Point, leg: LegKind| -> Result<(), PlanError> {
        if len > 0 && out[len - 1].p == p {
            return Ok(());
        }
        if len >= cap {
            return Err(PlanError::OutputFull { capacity: cap });
        }
        out[len] = Waypoint { p, leg };
        len += 1;
        Ok(())
    };
    push(out, ctx.start, LegKind::Auxiliary)?;
    let mut cur = ctx.start;
    let mut length = 0.0f32;
    let mut skipped = 0u32;
    let mut route = RoutePath::new();
    for v in visits.iter() {
        let s = segs[v.segment as usize];
        let (entry, exit) = if v.reversed { (s.b, s.a) } else { (s.a, s.b) };
        route.clear();
        match ctx.router.route(&ctx.space, cur, entry, &mut route) {
            Ok(l) => length += l,
            Err(_) => {
                skipped += 1;
                continue;
            }
        }
        for &p in route.iter().skip(1) {
            push(out, p, LegKind::Auxiliary)?;
        }
        push(out, entry, LegKind::Auxiliary)?;
        push(out, exit, LegKind::Main)?;
        length += entry.dist(exit);
        cur = exit;
    }
    Ok(Built { waypoints: len, length, main_segments: 0, targets: 0, skipped, goal_sure: false })
}
