//! The ISOC algorithm (paper, Section 2.3): Step A (map, robot), Step B (main lines and main
//! segments), Step C (visiting order and auxiliary segments), then completion and measurement.
//!
//! On top of the paper:
//! - the configuration space is exact for a disc robot, and only the region holding the start is
//!   covered (the rest is reported as unreachable);
//! - *completion*: lanes one robot width apart leave slivers uncovered along walls that are not
//!   parallel to the beam and in corners; the planner finds robot positions that cover them
//!   ([`crate::completion`]) and visits them as zero-length segments in the same tour;
//! - `auto` orients the beam by the length of the complete path rather than by `Gamma`.
//!
//! [`plan`] runs five stages, a file each: `validate.rs` (the parameters against the map and
//! the workspace), `step_a.rs` (Step A: the map, the configuration space, the region, its
//! exact geometry), `orient.rs` (the beam's orientation), `build.rs` (the complete path of
//! it, and `neighbours.rs`: `auto`'s neighbour builds) and `measure.rs` (its figures). Step B is [`crate::beam`] (orientation) and
//! [`crate::segments`] (main segments); Step C is [`crate::tour`] (visiting order) and
//! [`crate::route`] (auxiliary segments), put together per orientation by the crate's
//! `build.rs`; beyond the paper are [`crate::completion`], `auto.rs` and the baseline
//! [`crate::bcdc`].

mod build;
mod measure;
pub(crate) mod neighbours;
mod orient;
mod step_a;
mod validate;

use crate::grid::bitplane::BitPlane;
use crate::grid::obstacles::SureRuns;
use crate::grid::runrows::{count_runs, Plane};
use crate::workspace::{PlaneRuns, Workspace};

pub use crate::error::PlanError;
pub use crate::params::{Approach, PlanParams, DEFAULT_COVERAGE_GOAL_PCT};
pub use crate::path::{LegKind, PlanStats, PlanSummary, Shortfall, Waypoint};

/// Plans a coverage path over `map` (bit = 1: free pixel), writing the waypoints into `out`.
pub fn plan(
    map: &BitPlane,
    params: &PlanParams,
    ws: &mut Workspace,
    out: &mut [Waypoint],
) -> Result<PlanSummary, PlanError> {
    let checked = validate::validate(map, params, &ws.layout)?;
    let keep_best = ws.layout.keep_best_path;
    // Step A's scene and buffers used where they are, in its result (not moved out of it: a
    // second copy of them in this frame)
    match step_a::step_a(map, params, &checked, ws) {
        Ok((ref scene, ref mut bufs, counts)) => {
            orient_build_measure(params, scene, bufs, counts, keep_best, out)
        }
        Err(e) => Err(e),
    }
}

/// What Step A of a map makes, counted exactly by [`step_a_counts`]: the sizes a controller's
/// layout can take from the map rather than from a budget.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StepACounts {
    /// Runs of the coverable set and of the region
    /// ([`crate::workspace::WorkspaceLayout::with_run_planes`]).
    pub runs: PlaneRuns,
    /// Boundary pieces of the region
    /// ([`crate::workspace::WorkspaceLayout::with_boundary_pieces`]).
    pub boundary_pieces: usize,
    /// Runs of the sure pixels' planes ([`crate::workspace::WorkspaceLayout::with_sure_runs`];
    /// `None` when `ws`'s layout has no sure planes).
    pub sure: Option<SureRuns>,
}

/// [`StepACounts`] of `map` with `params`: Step A in `ws` (a workspace for the map: the host's
/// layout, or any that holds what Step A makes), as [`plan`] runs it, so a controller's build
/// counts on the host what the controller's plan of the same map will hold. Errors as
/// [`plan`]'s Step A.
pub fn step_a_counts(
    map: &BitPlane,
    params: &PlanParams,
    ws: &mut Workspace,
) -> Result<StepACounts, PlanError> {
    let checked = validate::validate(map, params, &ws.layout)?;
    let (scene, bufs, _) = step_a::step_a(map, params, &checked, ws)?;
    let runs = |p: &Plane| match p {
        Plane::Bits(bits) => count_runs(bits),
        Plane::Runs(runs) => runs.runs(),
    };
    let boundary_pieces = bufs.shortfall.boundary_pieces.map_or(scene.border.len(), |e| e.needed);
    Ok(StepACounts {
        runs: PlaneRuns { coverable: runs(&scene.coverable), region: runs(&scene.region) },
        boundary_pieces,
        sure: scene.space.obstacles.sure_runs(),
    })
}

/// The stages after Step A. A function of its own (not inlined): their results stay out of
/// the frame that holds Step A's (the Cortex-M budget of 1 KiB a frame).
#[inline(never)]
fn orient_build_measure(
    params: &PlanParams,
    scene: &crate::build::Scene,
    bufs: &mut crate::build::Buffers,
    counts: step_a::Counts,
    keep_best: bool,
    out: &mut [Waypoint],
) -> Result<PlanSummary, PlanError> {
    let orientation = orient::orient(params, scene, bufs, keep_best, out)?;
    let (angle, built) = build::build(params, scene, bufs, orientation, out)?;
    Ok(measure::measure(params, scene, bufs, angle, built, counts, out))
}
