//! The planner's memory: one arena the caller provides once, split into named regions.
//!
//! A host allocates the arena (`vec![0u64; layout.arena_words()]`); a controller declares it as
//! a `static` sized by [`WorkspaceLayout::for_map`] or [`WorkspaceLayout::for_needs`] (both
//! `const fn`). The planner never allocates. [`Workspace::new`] splits the arena once into the
//! typed regions of [`WorkspaceLayout::REGIONS`], in this order, each starting on an 8-byte
//! boundary; a region is reused phase by phase as the table says:
//!
//! | region ([`Buffer`]) | size | holds |
//! |---|---|---|
//! | `FreePlane` | [`WorkspaceLayout::plane_words`] | the map (speck-filtered), then the coverable set |
//! | `RegionPlane` | the same | the speck filter's marks, then the region being covered |
//! | (either, [`WorkspaceLayout::with_run_planes`]) | [`crate::grid::runrows::run_rows_words`] of the map's runs | the coverable set / the region as run-length rows (Step A builds both as bits across `Items`, `Visits`, `SavedVisits` and `Scratch`, [`WorkspaceLayout::TAIL`]) |
//! | `CoverPlane` | the same | the speck filter's marks ([`WorkspaceLayout::with_sure_runs`]: then each sure plane as bits before it is encoded), the c-space, the region's robust pixels, the boundary trace's marks, then the covered area |
//! | `Router` | [`WorkspaceLayout::route_words`] | the router's coarse grid, best table and heap; the links and routes it keeps for the plan |
//! | `BoundaryPieces` | [`WorkspaceLayout::boundary_pieces`] [`Item`]s | the region's boundary pieces |
//! | `RowExtents` | one [`RowSpan`] per row | the region's row extents |
//! | `ObstacleIndex` | [`crate::grid::obstacles::obstacle_index_words`] `u32`s ([`WorkspaceLayout::without_obstacle_blocks`]: [`crate::grid::obstacles::obstacle_row_index_words`]) | where each row's obstacle runs start, and each 64 px block of a row (without the block index: the row starts alone) |
//! | `ObstacleRuns` | [`WorkspaceLayout::obstacle_runs`] [`Run`]s | the obstacle runs |
//! | `SurePlanes` | [`crate::grid::obstacles::sure_words`] `u64`s ([`WorkspaceLayout::with_sure_runs`]: [`crate::grid::obstacles::sure_run_words`] of the map's runs) | the sure clear and sure blocked pixels ([`crate::grid::obstacles::SurePixels`]), as bits or run-length rows, and their coarse plane |
//! | `Items` | [`WorkspaceLayout::items`] [`Item`]s | main segments, then completion items |
//! | `Visits` | one [`Visit`] per item | the visiting order |
//! | `SavedVisits` | [`WorkspaceLayout::saved_visits`] [`Visit`]s | `auto`'s kept lane orders |
//! | `Scratch` | [`WorkspaceLayout::scratch_words`] `u32`s | the order's scratch (tour, neighbour lists, cost cache); completion's gains, costs and path index; the anchored beam's histogram; BCDC's cell tour and cache |
//!
//! The `Scratch` region holds the order of up to [`WorkspaceLayout::items`] items with its cost
//! cache in compact slots, the slot counts those of a *nominal* scratch of two-word slots
//! ([`WorkspaceLayout::scratch_nominal_words`]), so the orders are the nominal scratch's, bit
//! for bit, in fewer bytes (640 x 640: 135 000 B where the nominal scratch is 159 604 B). A
//! controller's lean scratch ([`WorkspaceLayout::with_lean_scratch`]) holds less still: the
//! plan's decisions keep the sizes of the full one, an order whose compact cache does not fit
//! emulates it in fewer slots, and what the lean scratch cannot hold is a capacity error, never
//! another plan (03_001: 92 932 B).
//!
//! The output waypoints are a slice of their own ([`WorkspaceLayout::max_waypoints`]): they
//! outlive the workspace's next plan.
//!
//! A controller trades instructions for RAM with layouts that plan the same paths, bit for bit
//! (the Cortex-M images use them all; `plan_maps --fingerprint --mcu` and `core/tests/maps.rs`
//! check it): [`WorkspaceLayout::with_lean_router`] (the router keeps no links nor routes),
//! [`WorkspaceLayout::without_sure_planes`] (no sure planes: every clearance test measured run
//! by run), [`WorkspaceLayout::with_lean_waypoints`] (an output of one build, a third of the
//! default: `auto` builds its winner again instead of keeping a copy of it) and
//! [`WorkspaceLayout::with_run_planes`] (the coverable set and the region as run-length rows:
//! 640 x 640, 03_001, 88 720 B less), [`WorkspaceLayout::with_sure_runs`] (the sure planes so:
//! 87 864 B less) and [`WorkspaceLayout::without_obstacle_blocks`] (no block index of the
//! obstacle runs: 12 800 B less). [`WorkspaceLayout::with_boundary_pieces`] sizes the pieces' region to the
//! map's count. The counts of the last three come from the map, exactly:
//! [`crate::plan::step_a_counts`] runs Step A on the host (`embedded/build.rs` does so).
//! [`WorkspaceLayout::with_lean_scratch`] makes the order scratch smaller than the sizes the
//! plan's decisions are taken from (03_001: 135 000 -> 92 932 B): the same plans, or the
//! scratch's capacity error.
//!
//! # Stack
//! Beside the arena the planner needs only a small stack. **Budget: no core function reserves a
//! frame larger than 1 KiB** (`FRAME_BUDGET` in `tests/tests/mcu.rs`, which reads every core
//! function's frame from the `.stack_sizes` of the Cortex-M images `scripts/mcu.sh` builds and
//! fails on a new one over it), so every buffer of more than a few hundred bytes is a region of
//! the arena, or is lent from a region that is idle at that step:
//!
//! | buffer | size | lent from |
//! |---|---:|---|
//! | the fills' seed stacks ([`crate::grid::flood::SeedStack`]) | [`crate::grid::flood::FLOOD_STACK`] words, 8 KiB | `Router`, before the router is made |
//! | the speck filter's marks | a plane | `CoverPlane`, before the c-space |
//! | `coverable_in_place`'s row | a row | `Router`, before the router is made |
//! | the boundary piece builder's points | [`crate::completion::boundary::PIECE_POINTS`], 2 KiB | `Router`, before the router is made |
//! | the router's own route path ([`crate::route::RoutePath`]) | [`crate::route::ROUTE_PATH_WORDS`], 2 KiB | `Router`: its last words, always |
//! | the wall-direction histograms | [`crate::beam::walls::WALL_SCRATCH_WORDS`], 1.4 KiB | `Scratch`, before `auto`'s estimates |
//! | the lane cutters' blocked intervals ([`crate::grid::obstacles::PieceIntervals`]) | [`crate::grid::obstacles::PIECE_INTERVAL_WORDS`], 1 KiB | `Scratch`, while lanes are cut (BCDC: after its cells, adjacency and lane counters) |
//!
//! and the planner keeps only the largest region ([`crate::grid::regions::largest_region`]),
//! not the 1 KiB list of [`crate::grid::regions::find_regions`].
//!
//! (Row buffers and disc tables sized for `MAX_MAP_SIDE` are gone: rows are dilated and inverted
//! word by word, a [`crate::grid::morph::Disc`] tables 128 rows.) No core function is over the
//! budget (Cortex-M4F and M3, release, `-Z emit-stack-sizes`; each frame alone, not a call
//! chain's depth; `KNOWN_OVER_BUDGET` in `tests/tests/mcu.rs` is empty). Of the frames of
//! 1.0-42.7 KiB issue 25 listed, BCDC's cell graph and decomposition moved into `Scratch`,
//! `segments::lane_pieces` lends the intervals above, and the others held buffers of callees
//! inlined into them; those callees are functions of their own now (`#[inline(never)]`, each said where it stands): the
//! plan's stages, the lane cutters, the router's search, route reconstruction and local window
//! search, `auto`'s proxy minima and anchors check, the greedy cell step's option list,
//! completion's `completion_targets` and `rasterize_leg`.
//!
//! The painted stack high-water of a whole plan (`isoc plan`'s default approach, robot 17 px) is
//! 8.1-8.3 KiB (8 336-8 500 B) on the Cortex-M4F, 7.9-8.0 KiB (8 072-8 144 B) on the Cortex-M3
//! with the sure planes as runs and no obstacle block index (`bash scripts/mcu.sh`; 7 872-8 132
//! and 7 728 B with the run-length planes alone, Step A's work on bit planes a frame of its own
//! under `step_a`; 7 632 B on the M4F's 03_001 before them; it was
//! 60 KB while the speck filter's span list sat on the stack, 9 072 B on the M4F before issue
//! 25's frames); `scripts/mcu.sh` prints it per map.

use crate::beam::walls::WALL_SCRATCH_WORDS;
use crate::beam::RowSpan;
use crate::completion::prune::PRUNE_SCRATCH_WORDS;
use crate::error::{Buffer, CapacityError, PlanError};
use crate::grid::bitplane::plane_words;
use crate::grid::flood::FLOOD_STACK;
use crate::grid::morph::MAX_MAP_SIDE;
use crate::grid::obstacles::{
    obstacle_index_words, obstacle_row_index_words, sure_run_words, sure_words, Run, SureRuns,
};
use crate::grid::runrows::run_rows_words;
use crate::path::Waypoint;
use crate::route::{route_scratch_words, route_scratch_words_lean};
use crate::tour::{
    order_scratch_words, order_scratch_words_lean, order_scratch_words_within, Item, Visit,
};

/// Main segments budgeted per main line (each obstacle a line crosses adds one).
pub const SEGMENTS_PER_LINE: usize = 10;
/// Segments budgeted on top (short lines, noise).
pub const SEGMENTS_EXTRA: usize = 64;
/// Waypoints budgeted per item (its two ends plus the route to it).
pub const WAYPOINTS_PER_SEGMENT: usize = 6;
/// Waypoints budgeted per item by [`WorkspaceLayout::with_lean_waypoints`] (a controller's
/// output): its two ends, the routes sharing what point targets (one waypoint each) and the
/// item slots a plan does not fill leave. The ten test maps plan the same down to outputs of 0.3
/// to 1.3 waypoints per item slot (03_001: 2 072 for 1 668 slots, its largest build). A build
/// that does not fit fails the plan with the capacity error of [`Buffer::Waypoints`], which says
/// how many, but for `auto`'s lapped and BCDC builds: those are left out of its choice, which
/// can change the plan.
pub const LEAN_WAYPOINTS_PER_SEGMENT: usize = 2;
/// Completion items budgeted per main segment by [`Needs::for_map`]: enough for the ten test
/// maps (at most 0.7 per main segment in the plans kept); a room cluttered with small obstacles
/// needs more, which a plan reports ([`crate::plan::Shortfall`]).
pub const DEFAULT_TARGETS_PER_MAIN: usize = 1;
/// Obstacle runs budgeted per map row by [`Needs::for_map`]: the ten test maps have 2.1 to 4.8
/// on average; [`Needs::with_obstacle_runs`] sizes for a given map.
pub const DEFAULT_OBSTACLE_RUNS_PER_ROW: usize = 8;
/// Of the item budget of [`Needs::for_map`], one slot in this many holds boundary pieces (and as
/// many visits hold `auto`'s kept lane orders).
pub const BORDER_SHARE: usize = 3;

/// What a workspace must hold for maps up to `width` x `height`: the default budgets of
/// [`Needs::for_map`], or the counts a host knows (the obstacle runs of its map, what a plan
/// reported it needed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Needs {
    /// Largest map width, px.
    pub width: usize,
    /// Largest map height, px.
    pub height: usize,
    /// Obstacle runs of the map ([`crate::grid::obstacles::count_obstacle_runs`]).
    pub obstacle_runs: usize,
    /// Main segments plus completion items.
    pub items: usize,
    /// Boundary pieces of the region.
    pub boundary_pieces: usize,
}

impl Needs {
    /// The default budgets for maps up to `width` x `height` and a robot at least
    /// `robot_width_px` wide: [`SEGMENTS_PER_LINE`] main segments per main line and
    /// [`DEFAULT_TARGETS_PER_MAIN`] completion items per main segment, of which a
    /// [`BORDER_SHARE`]th hold boundary pieces, and [`DEFAULT_OBSTACLE_RUNS_PER_ROW`] obstacle
    /// runs per row.
    pub const fn for_map(width: usize, height: usize, robot_width_px: f32) -> Needs {
        Self::for_map_with_targets(width, height, robot_width_px, DEFAULT_TARGETS_PER_MAIN)
    }

    /// [`Self::for_map`] with `targets_per_main` completion items per main segment.
    pub const fn for_map_with_targets(
        width: usize,
        height: usize,
        robot_width_px: f32,
        targets_per_main: usize,
    ) -> Needs {
        let b = if robot_width_px >= 1.0 { robot_width_px } else { 1.0 };
        // lines of the beam: at most the diagonal over the spacing, plus the two extremes
        let diag = width + height; // >= the diagonal, exact enough for a budget
        let lines = (diag as f32 / b) as usize + 2;
        let main = lines * SEGMENTS_PER_LINE + SEGMENTS_EXTRA;
        let total = (1 + targets_per_main) * main;
        Needs {
            width,
            height,
            obstacle_runs: DEFAULT_OBSTACLE_RUNS_PER_ROW * height + 64,
            items: total - total / BORDER_SHARE,
            boundary_pieces: total / BORDER_SHARE,
        }
    }

    /// These needs with exactly `runs` obstacle runs (a host counts them with
    /// [`crate::grid::obstacles::count_obstacle_runs`]).
    pub const fn with_obstacle_runs(self, runs: usize) -> Needs {
        Needs { obstacle_runs: runs, ..self }
    }

    /// These needs grown to what a plan reported it lacked (`None`: nothing to grow).
    pub fn covering(self, shortfall: &crate::path::Shortfall) -> Option<Needs> {
        let mut n = self;
        if let Some(e) = shortfall.items {
            n.items = n.items.max(e.needed);
        }
        if let Some(e) = shortfall.boundary_pieces {
            n.boundary_pieces = n.boundary_pieces.max(e.needed);
        }
        (n != self).then_some(n)
    }
}

/// Sizes of every region of a [`Workspace`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WorkspaceLayout {
    /// Largest map width, px.
    pub width: usize,
    /// Largest map height, px.
    pub height: usize,
    /// `u64` words of one bit plane.
    pub plane_words: usize,
    /// `u64` words of the router's scratch.
    pub route_words: usize,
    /// Main segments plus completion items.
    pub items: usize,
    /// Boundary pieces.
    pub boundary_pieces: usize,
    /// Visits `auto` keeps aside (the lane orders of its finalists).
    pub saved_visits: usize,
    /// Obstacle runs ([`crate::grid::obstacles::count_obstacle_runs`] of the map must not exceed
    /// it).
    pub obstacle_runs: usize,
    /// `u32` words of the scratch: what the order of up to [`Self::items`] items takes of a
    /// scratch of [`Self::scratch_nominal_words`] ([`order_scratch_words_within`]: its cost
    /// cache in compact slots), or the histograms' words if more.
    pub scratch_words: usize,
    /// The scratch's nominal length: the words it would have with cost caches of two-word slots
    /// ([`order_scratch_words`] of every item slot and boundary piece, or the histograms').
    /// The caches' slot counts are computed from it, not from [`Self::scratch_words`], so the
    /// order (and BCDC's cell order) is the one of the nominal scratch ([`crate::tour`]'s
    /// `Costs`): plans do not depend on the compact slots.
    pub scratch_nominal_words: usize,
    /// Waypoints the output slice should hold.
    pub max_waypoints: usize,
    /// The sure pixels' planes are built ([`Buffer::SurePlanes`]): the exact clearance test's
    /// index, which settles most tests before any obstacle run is measured. Without them every
    /// test is measured run by run: the same answers ([`crate::grid::obstacles::SurePixels`]),
    /// in more instructions.
    pub sure_planes: bool,
    /// `auto` keeps a copy of its best path so far in the second half of the output (no
    /// rebuild of the winner). Without, the output holds one build at a time and the winner is
    /// built again unless it was the last: the same plan, in more instructions.
    pub keep_best_path: bool,
    /// The coverable set and the region kept as run-length rows of these many runs
    /// ([`Self::with_run_planes`]), not as bit planes (`None`: bit planes).
    pub plane_runs: Option<PlaneRuns>,
    /// The sure pixels' planes kept as run-length rows of these many runs
    /// ([`Self::with_sure_runs`]), not as bit planes (`None`: bit planes).
    pub sure_runs: Option<SureRuns>,
    /// The obstacle index holds the block index (where a query's walk along a row starts);
    /// without ([`Self::without_obstacle_blocks`]) a query searches the row: the same answers.
    pub obstacle_blocks: bool,
    /// The scratch region holds [`Self::scratch_lean_words`], not [`Self::scratch_words`]
    /// ([`Self::with_lean_scratch`]); what the plan does is still computed from
    /// [`Self::scratch_words`] and [`Self::scratch_nominal_words`].
    pub lean_scratch: bool,
}

/// Runs of the planes a controller keeps as run-length rows
/// ([`crate::grid::runrows::RunRows`]), counted from the map by [`crate::plan::step_a_counts`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlaneRuns {
    /// Runs of the coverable set (the free plane's region).
    pub coverable: usize,
    /// Runs of the region being covered (the region plane's).
    pub region: usize,
}

impl WorkspaceLayout {
    /// The regions of the arena, in order.
    pub const REGIONS: [Buffer; 13] = [
        Buffer::FreePlane,
        Buffer::RegionPlane,
        Buffer::CoverPlane,
        Buffer::Router,
        Buffer::BoundaryPieces,
        Buffer::RowExtents,
        Buffer::ObstacleIndex,
        Buffer::ObstacleRuns,
        Buffer::SurePlanes,
        Buffer::Items,
        Buffer::Visits,
        Buffer::SavedVisits,
        Buffer::Scratch,
    ];

    /// The last regions of the arena, which Step A does not use: with the run planes
    /// ([`Self::with_run_planes`]) it builds its two bit planes across them (from the start of
    /// `Items`), then they are split and zeroed ([`Workspace`]'s tail).
    pub const TAIL: [Buffer; 4] =
        [Buffer::Items, Buffer::Visits, Buffer::SavedVisits, Buffer::Scratch];

    /// Bytes of the regions of [`Self::TAIL`] before the scratch, each rounded up to whole
    /// `u64` words.
    const fn tail_before_scratch(&self) -> usize {
        self.region_bytes(Buffer::Items).div_ceil(8) * 8
            + self.region_bytes(Buffer::Visits).div_ceil(8) * 8
            + self.region_bytes(Buffer::SavedVisits).div_ceil(8) * 8
    }

    /// The layout of [`Needs::for_map`]: maps up to `width` x `height`, a robot at least
    /// `robot_width_px` wide, the default budgets.
    pub const fn for_map(width: usize, height: usize, robot_width_px: f32) -> WorkspaceLayout {
        Self::for_needs(Needs::for_map(width, height, robot_width_px))
    }

    /// The layout that holds `needs`: the planes and the router for the map size, the item,
    /// boundary and obstacle buffers as counted, the scratch and the output for all the items.
    pub const fn for_needs(needs: Needs) -> WorkspaceLayout {
        let (w, h) = (needs.width, needs.height);
        let segments = needs.items + needs.boundary_pieces;
        let order = order_scratch_words(segments);
        // the order sees at most the item slots: the words it takes of the nominal scratch
        let nominal = if order > histogram_words(w, h) { order } else { histogram_words(w, h) };
        let order = order_scratch_words_within(needs.items, nominal);
        let histogram = histogram_words(w, h);
        // the router's region also holds the fills' seeds before the router is made
        let route = route_scratch_words(w, h);
        WorkspaceLayout {
            width: w,
            height: h,
            plane_words: plane_words(w, h),
            route_words: if route > FLOOD_STACK { route } else { FLOOD_STACK },
            items: needs.items,
            boundary_pieces: needs.boundary_pieces,
            saved_visits: segments / BORDER_SHARE,
            obstacle_runs: needs.obstacle_runs,
            scratch_words: if order > histogram { order } else { histogram },
            scratch_nominal_words: nominal,
            max_waypoints: segments * WAYPOINTS_PER_SEGMENT,
            sure_planes: true,
            keep_best_path: true,
            plane_runs: None,
            sure_runs: None,
            obstacle_blocks: true,
            lean_scratch: false,
        }
    }

    /// This layout with a scratch region of [`Self::scratch_lean_words`] (a controller's: 640 x
    /// 640, 03_001, 135 000 -> 92 932 B, the order of 1 112 items). Every decision is still
    /// taken from the scratch's nominal sizes ([`Self::scratch_words`], completion's room and
    /// the cost caches' slot counts from [`Self::scratch_nominal_words`]), so a plan is the one
    /// of the full scratch or the [`Buffer::Scratch`] capacity error, never another plan: an
    /// order whose compact cost cache does not fit keeps its nominal table emulated in fewer
    /// slots (`tour/costs.rs`, `Costs`), which fails the order when the keys outgrow it.
    pub const fn with_lean_scratch(self) -> WorkspaceLayout {
        WorkspaceLayout { lean_scratch: true, ..self }
    }

    /// `u32` words of a lean scratch ([`Self::with_lean_scratch`]): the most of Step A's two
    /// bit planes (with [`Self::with_run_planes`]; what [`Self::TAIL`]'s other regions do not
    /// hold), the histograms and any order of up to
    /// [`Self::items`] items with its nominal cost cache emulated in half its slots
    /// ([`order_scratch_words_lean`]); never more than [`Self::scratch_words`].
    pub const fn scratch_lean_words(&self) -> usize {
        // Step A's two bit planes, from the items' region on (the tail): what the items, visits
        // and saved visits do not hold
        let planes = if self.plane_runs.is_some() {
            (16 * self.plane_words).saturating_sub(self.tail_before_scratch()).div_ceil(4)
        } else {
            0
        };
        let order = order_scratch_words_lean(self.items, self.scratch_nominal_words);
        let histogram = histogram_words(self.width, self.height);
        let mut words = if planes > order { planes } else { order };
        if histogram > words {
            words = histogram;
        }
        // completion's candidates (gains, costs and ratios: up to three words an item slot) and
        // the prune's stake and table, which take the room of the nominal scratch
        if 4 * self.items > words {
            words = 4 * self.items;
        }
        if PRUNE_SCRATCH_WORDS > words {
            words = PRUNE_SCRATCH_WORDS;
        }
        if words < self.scratch_words {
            words
        } else {
            self.scratch_words
        }
    }

    /// This layout without the sure pixels' planes (a controller's: 640 x 640, 101 KiB less;
    /// the same plans in more instructions, see [`Self::sure_planes`]).
    pub const fn without_sure_planes(self) -> WorkspaceLayout {
        WorkspaceLayout { sure_planes: false, ..self }
    }

    /// This layout with an output of [`LEAN_WAYPOINTS_PER_SEGMENT`] waypoints per item slot
    /// (a third of [`WAYPOINTS_PER_SEGMENT`]'s), which holds one build: `auto` keeps no copy of
    /// its best path ([`Self::keep_best_path`]) and builds the winner again unless it was the
    /// last (the same plan, in more instructions). The slots are those the output was sized for
    /// ([`Self::max_waypoints`] over [`WAYPOINTS_PER_SEGMENT`]), whatever
    /// [`Self::with_boundary_pieces`] made of the pieces' region.
    pub const fn with_lean_waypoints(self) -> WorkspaceLayout {
        if !self.keep_best_path {
            return self; // lean already
        }
        let segments = self.max_waypoints / WAYPOINTS_PER_SEGMENT;
        WorkspaceLayout {
            max_waypoints: segments * LEAN_WAYPOINTS_PER_SEGMENT,
            keep_best_path: false,
            ..self
        }
    }

    /// This layout with the coverable set and the region as run-length rows of `runs` runs (a
    /// controller's: 640 x 640, 03_001, 88 720 B less), counted from the map by
    /// [`crate::plan::step_a_counts`]. Step A builds both planes as bits across the items',
    /// visits', saved visits' and scratch regions ([`Self::TAIL`], idle until Step A is done;
    /// they must hold two planes, else a capacity error of [`Buffer::Scratch`]), then encodes
    /// them; a map with more runs than these fails the plan
    /// with the capacity error of [`Buffer::FreePlane`] or [`Buffer::RegionPlane`], in `u64`
    /// words. The same plans, in a few more instructions (a pixel found among its row's runs).
    pub const fn with_run_planes(self, runs: PlaneRuns) -> WorkspaceLayout {
        WorkspaceLayout { plane_runs: Some(runs), ..self }
    }

    /// This layout with the sure pixels' planes as run-length rows of `runs` runs (a
    /// controller's: 640 x 640, 03_001, 103 680 -> 18 376 B), counted from the map by
    /// [`crate::plan::step_a_counts`]. Step A builds each plane as bits in the covered-area
    /// plane (idle between the speck filter and the c-space), then encodes it
    /// ([`crate::grid::obstacles::SurePixels::build_runs`]); a map with more runs than these
    /// fails the plan with the capacity error of [`Buffer::SurePlanes`]. The same plans, in a
    /// few more instructions (a row's squares found among its runs). No effect without the sure
    /// planes ([`Self::without_sure_planes`]).
    pub const fn with_sure_runs(self, runs: SureRuns) -> WorkspaceLayout {
        WorkspaceLayout { sure_runs: Some(runs), ..self }
    }

    /// This layout without the obstacle runs' block index (a controller's: 640 x 640, 12 800 B
    /// less): a query finds a row's first run by a walk along the row
    /// ([`crate::grid::obstacles::Obstacles::build_without_blocks`]), the same run; the same
    /// plans, in a few more instructions.
    pub const fn without_obstacle_blocks(self) -> WorkspaceLayout {
        WorkspaceLayout { obstacle_blocks: false, ..self }
    }

    /// This layout with room for exactly `pieces` boundary pieces (a controller's, counted from
    /// the map by [`crate::plan::step_a_counts`]: 03_001, 382 where the budget is 556). Only
    /// the region of the pieces changes: the output, the saved visits and the order scratch
    /// keep the sizes the budget gave them (the order's cache slots come from the nominal
    /// scratch), so the plans are the budget's. Never more than the budget's room (a map that
    /// needs more, furn_03's 917 against 756, would otherwise get a plan of its own): a map
    /// with more pieces is the plan's shortfall of [`Buffer::BoundaryPieces`], as with the
    /// budget.
    pub const fn with_boundary_pieces(self, pieces: usize) -> WorkspaceLayout {
        let pieces = if pieces < self.boundary_pieces { pieces } else { self.boundary_pieces };
        WorkspaceLayout { boundary_pieces: pieces, ..self }
    }

    /// This layout with room for exactly `runs` obstacle runs.
    pub const fn with_obstacle_runs(self, runs: usize) -> WorkspaceLayout {
        WorkspaceLayout { obstacle_runs: runs, ..self }
    }

    /// This layout with the router's fewest words ([`route_scratch_words_lean`]): it keeps no
    /// links nor routes between searches, so a plan routes more slowly (640 x 640: 97 KiB
    /// less), with the same result.
    pub const fn with_lean_router(self) -> WorkspaceLayout {
        let route = route_scratch_words_lean(self.width, self.height);
        WorkspaceLayout {
            route_words: if route > FLOOD_STACK { route } else { FLOOD_STACK },
            ..self
        }
    }

    /// Bytes of region `buffer` (0 for a buffer that is not a region of the arena).
    pub const fn region_bytes(&self, buffer: Buffer) -> usize {
        let (item, visit) = (core::mem::size_of::<Item>(), core::mem::size_of::<Visit>());
        match buffer {
            Buffer::FreePlane => match self.plane_runs {
                Some(runs) => run_rows_words(self.height, runs.coverable) * 8,
                None => self.plane_words * 8,
            },
            Buffer::RegionPlane => match self.plane_runs {
                Some(runs) => run_rows_words(self.height, runs.region) * 8,
                None => self.plane_words * 8,
            },
            Buffer::CoverPlane => self.plane_words * 8,
            Buffer::Router => self.route_words * 8,
            Buffer::Items => self.items * item,
            Buffer::BoundaryPieces => self.boundary_pieces * item,
            Buffer::Visits => self.items * visit,
            Buffer::SavedVisits => self.saved_visits * visit,
            Buffer::RowExtents => self.height * core::mem::size_of::<RowSpan>(),
            Buffer::ObstacleIndex if self.obstacle_blocks => {
                obstacle_index_words(self.width, self.height) * 4
            }
            Buffer::ObstacleIndex => obstacle_row_index_words(self.height) * 4,
            Buffer::ObstacleRuns => self.obstacle_runs * core::mem::size_of::<Run>(),
            Buffer::SurePlanes if self.sure_planes => match self.sure_runs {
                Some(runs) => sure_run_words(self.width, self.height, runs) * 8,
                None => sure_words(self.width, self.height) * 8,
            },
            Buffer::Scratch if self.lean_scratch => self.scratch_lean_words() * 4,
            Buffer::Scratch => self.scratch_words * 4,
            _ => 0,
        }
    }

    /// `u64` words of the arena: every region, each rounded up to whole words.
    pub const fn arena_words(&self) -> usize {
        let mut words = 0;
        let mut i = 0;
        while i < Self::REGIONS.len() {
            words += self.region_bytes(Self::REGIONS[i]).div_ceil(8);
            i += 1;
        }
        words
    }

    /// Bytes of the workspace (the arena; the output waypoints are apart).
    pub const fn bytes(&self) -> usize {
        self.arena_words() * 8
    }

    /// Bytes of an output slice of [`Self::max_waypoints`] waypoints.
    pub const fn waypoint_bytes(&self) -> usize {
        self.max_waypoints * core::mem::size_of::<Waypoint>()
    }
}

/// `u32` words of the scratch's histograms: the anchored beam's, a bin per pixel of extent (at
/// most `w + h`) plus two, and before them the wall directions'.
const fn histogram_words(w: usize, h: usize) -> usize {
    let beam = w + h + 3;
    if beam > WALL_SCRATCH_WORDS {
        beam
    } else {
        WALL_SCRATCH_WORDS
    }
}

/// The planner's working memory: the caller's arena, split into its regions.
#[derive(Debug)]
pub struct Workspace<'a> {
    pub(crate) layout: WorkspaceLayout,
    pub(crate) free: &'a mut [u64],
    pub(crate) region: &'a mut [u64],
    pub(crate) cover: &'a mut [u64],
    pub(crate) route: &'a mut [u64],
    pub(crate) boundary: &'a mut [Item],
    pub(crate) rows: &'a mut [RowSpan],
    pub(crate) obstacle_index: &'a mut [u32],
    pub(crate) obstacle_runs: &'a mut [Run],
    pub(crate) sure: &'a mut [u64],
    /// The regions of [`WorkspaceLayout::TAIL`] as one run of words, which Step A may lend
    /// (its bit planes) before [`Tail::split`] makes them the items, visits, saved visits and
    /// scratch.
    pub(crate) tail: &'a mut [u64],
}

/// The regions of [`WorkspaceLayout::TAIL`], split.
pub(crate) struct Tail<'a> {
    pub(crate) items: &'a mut [Item],
    pub(crate) visits: &'a mut [Visit],
    pub(crate) saved: &'a mut [Visit],
    pub(crate) scratch: &'a mut [u32],
}

impl<'a> Tail<'a> {
    /// `tail` (a workspace's, whatever it held) split as `layout` says, the items and visits
    /// zeroed (a valid value of each).
    pub(crate) fn split(layout: &WorkspaceLayout, tail: &'a mut [u64]) -> Result<Self, PlanError> {
        let mut rest: &'a mut [u8] = bytemuck::cast_slice_mut(tail);
        let mut take = |buffer: Buffer| -> &'a mut [u8] {
            let bytes = layout.region_bytes(buffer);
            let (region, more) = core::mem::take(&mut rest).split_at_mut(bytes.div_ceil(8) * 8);
            rest = more;
            &mut region[..bytes]
        };
        Ok(Tail {
            items: checked(take(Buffer::Items))?,
            visits: checked(take(Buffer::Visits))?,
            saved: checked(take(Buffer::SavedVisits))?,
            scratch: cast(take(Buffer::Scratch))?,
        })
    }
}

impl<'a> Workspace<'a> {
    /// The workspace of `layout` over `arena` (at least [`WorkspaceLayout::arena_words`] words;
    /// its contents do not matter).
    pub fn new(layout: &WorkspaceLayout, arena: &'a mut [u64]) -> Result<Self, PlanError> {
        if layout.width > MAX_MAP_SIDE || layout.height > MAX_MAP_SIDE {
            return Err(PlanError::MapTooLarge {
                width: layout.width,
                height: layout.height,
                max_width: MAX_MAP_SIDE,
                max_height: MAX_MAP_SIDE,
            });
        }
        let needed = layout.arena_words();
        CapacityError::check(Buffer::Arena, needed, arena.len())?;
        let mut rest: &'a mut [u8] = bytemuck::cast_slice_mut(&mut arena[..needed]);
        let mut take = |buffer: Buffer| -> &'a mut [u8] {
            let bytes = layout.region_bytes(buffer);
            let (region, tail) = core::mem::take(&mut rest).split_at_mut(bytes.div_ceil(8) * 8);
            rest = tail;
            &mut region[..bytes]
        };
        let words = |b: &'a mut [u8]| -> Result<&'a mut [u64], PlanError> { cast(b) };
        let ints = |b: &'a mut [u8]| -> Result<&'a mut [u32], PlanError> { cast(b) };
        let ws = Workspace {
            layout: *layout,
            free: words(take(Buffer::FreePlane))?,
            region: words(take(Buffer::RegionPlane))?,
            cover: words(take(Buffer::CoverPlane))?,
            route: words(take(Buffer::Router))?,
            boundary: checked(take(Buffer::BoundaryPieces))?,
            rows: cast(take(Buffer::RowExtents))?,
            obstacle_index: ints(take(Buffer::ObstacleIndex))?,
            obstacle_runs: cast(take(Buffer::ObstacleRuns))?,
            sure: words(take(Buffer::SurePlanes))?,
            tail: words(core::mem::take(&mut rest))?,
        };
        Ok(ws)
    }

    /// The layout this workspace was built for.
    pub fn layout(&self) -> &WorkspaceLayout {
        &self.layout
    }
}

/// A region of plain numbers (every bit pattern valid).
fn cast<T: bytemuck::Pod>(bytes: &mut [u8]) -> Result<&mut [T], PlanError> {
    let len = bytes.len();
    bytemuck::try_cast_slice_mut(bytes).map_err(|_| misfit(len))
}

/// A region of items or visits: zeroed first, which is a valid value of each.
fn checked<T: bytemuck::CheckedBitPattern + bytemuck::NoUninit>(
    bytes: &mut [u8],
) -> Result<&mut [T], PlanError> {
    bytes.fill(0);
    let len = bytes.len();
    bytemuck::checked::try_cast_slice_mut(bytes).map_err(|_| misfit(len))
}

/// A region that does not cast (cannot happen: every region starts on an 8-byte boundary of the
/// `u64` arena and holds whole elements).
fn misfit(bytes: usize) -> PlanError {
    PlanError::Capacity(CapacityError { buffer: Buffer::Arena, needed: bytes, capacity: 0 })
}
