//! The plan's first stage: the parameters and the map checked against each other and the
//! workspace, before anything is built.

use crate::completion::coverage::staircase_ripple;
use crate::grid::bitplane::BitPlane;
use crate::grid::morph::check_radius;
use crate::workspace::WorkspaceLayout;

use super::{PlanError, PlanParams};

/// What the checks established.
#[derive(Clone, Copy, Debug)]
pub(super) struct Checked {
    /// Map width, px.
    pub(super) w: usize,
    /// Map height, px.
    pub(super) h: usize,
    /// Robot width, px.
    pub(super) rw: f32,
    /// The clearance radius: every point of the path keeps this far from the obstacles.
    pub(super) clearance: f32,
    /// [`PlanParams::turn_cost_px_per_rad`], checked.
    pub(super) turn_cost: f32,
}

/// Checks `params` and `map` against each other and the workspace `lay`.
#[inline(never)] // a frame of its own (not summed into plan's: the 1 KiB frame budget)
pub(super) fn validate(
    map: &BitPlane,
    params: &PlanParams,
    lay: &WorkspaceLayout,
) -> Result<Checked, PlanError> {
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
    // the largest disc the planner builds: the robust part of the region's (Step A), or the
    // sure pixels' (r + SURE_MARGIN_PX), whichever is wider
    let sure = clearance + crate::grid::obstacles::SURE_MARGIN_PX as f32;
    check_radius((clearance + staircase_ripple(clearance)).max(sure))?;
    Ok(Checked { w, h, rw, clearance, turn_cost })
}
