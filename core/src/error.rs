//! Why planning failed.

use core::fmt;

use crate::route::RouteError;
use crate::tour::OrderError;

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
