//! The drive model: how long a Khepera III takes to drive a path, and what `auto` minimises
//! (the length, or the driving time that the model says).

use khepera_protocol::motion::{counts_to_mm, trapezoid_time_s, Compiler, DriveConfig, MoveKind};
use serde::Serialize;

/// The drive model of the time estimate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Drive {
    /// Peak speed on straights, mm/s.
    pub speed_mm_s: f64,
    /// Peak rate of in-place rotations, degrees/s.
    pub turn_deg_s: f64,
    /// Acceleration of the wheels, mm/s² (rotations: `2a / wheel_base`).
    pub accel_mm_s2: f64,
    /// Time added per move, s.
    pub per_move_overhead_s: f64,
    /// Wheel base, mm.
    pub wheel_base_mm: f64,
}

impl Drive {
    /// A Khepera III on firmware 2.x: [`DriveConfig::default`]'s profile speed (15 000 units ≈
    /// 104.2 mm/s), acceleration (200 mm/s²), and the turn rate of the wheels at that speed in
    /// opposite directions (2v / 88 mm ≈ 135.6 °/s).
    pub fn khepera3() -> Drive {
        Drive::from_config(&DriveConfig::default())
    }

    /// The model the motion compiler's `est_duration_s` uses for `cfg`.
    pub fn from_config(cfg: &DriveConfig) -> Drive {
        let v = cfg.max_speed_mm_s();
        Drive {
            speed_mm_s: v,
            turn_deg_s: (2.0 * v / cfg.wheel_base_mm).to_degrees(),
            accel_mm_s2: cfg.est_acc_mm_s2,
            per_move_overhead_s: cfg.per_move_overhead_s,
            wheel_base_mm: cfg.wheel_base_mm,
        }
    }

    /// The default drive with the straight speed and/or turn rate replaced. A new speed without
    /// a new turn rate keeps the compiler's coupling (turn rate = 2v / wheel base).
    pub fn with(speed_mm_s: Option<f64>, turn_deg_s: Option<f64>) -> Drive {
        let mut d = Drive::khepera3();
        if let Some(v) = speed_mm_s {
            d.speed_mm_s = v;
            d.turn_deg_s = (2.0 * v / d.wheel_base_mm).to_degrees();
        }
        if let Some(w) = turn_deg_s {
            d.turn_deg_s = w;
        }
        d
    }
}

/// What `auto` (and BCDC's choice of sweep) minimises over the complete paths it builds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Objective {
    /// The path length (the paper's measure).
    #[default]
    Length,
    /// The driving time: each radian of turning costs the straight distance driven meanwhile
    /// (straight speed over turn rate of the drive model).
    Time,
}

impl Objective {
    /// Its command-line (and plan file) name.
    pub fn name(self) -> &'static str {
        match self {
            Objective::Length => "length",
            Objective::Time => "time",
        }
    }

    /// [`PlanParams::turn_cost_px_per_rad`](isoc_core::plan::PlanParams::turn_cost_px_per_rad) for this objective, `drive` and a map resolution.
    pub fn turn_cost_px_per_rad(self, drive: &Drive, resolution_mm_per_px: f64) -> f32 {
        match self {
            Objective::Length => 0.0,
            Objective::Time => {
                (drive.speed_mm_s / (drive.turn_deg_s.to_radians() * resolution_mm_per_px)) as f32
            }
        }
    }
}

/// Estimated time for a Khepera III to drive `waypoints_mm` (starting already facing the first
/// leg), s: the moves of the motion compiler, each a trapezoidal profile. `None` if the compiler
/// refuses the path (e.g. a counter overflow).
pub fn drive_time_s(waypoints_mm: &[(f64, f64)], drive: &Drive) -> Option<f64> {
    let cfg = DriveConfig::default();
    let mut c = Compiler::new(waypoints_mm, None, &cfg);
    let turn_rad_s = drive.turn_deg_s.to_radians();
    let turn_acc = 2.0 * drive.accel_mm_s2 / drive.wheel_base_mm;
    let mut prev = (0i64, 0i64);
    let mut t = 0.0;
    for m in c.by_ref() {
        let (dl, dr) = (i64::from(m.left) - prev.0, i64::from(m.right) - prev.1);
        prev = (i64::from(m.left), i64::from(m.right));
        let wheel = counts_to_mm(dl.abs().max(dr.abs()), &cfg);
        t += drive.per_move_overhead_s
            + match m.kind {
                MoveKind::Straight => trapezoid_time_s(wheel, drive.speed_mm_s, drive.accel_mm_s2),
                MoveKind::Rotate => {
                    trapezoid_time_s(2.0 * wheel / cfg.wheel_base_mm, turn_rad_s, turn_acc)
                }
            };
    }
    match c.error() {
        Some(_) => None,
        None => Some(t),
    }
}
