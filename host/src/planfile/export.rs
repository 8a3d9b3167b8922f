//! A plan's path for other tools: CSV, a ROS `nav_msgs/Path` as YAML, GeoJSON.
//!
//! Every format gives the path in the ROS map frame (metres, x right, y up;
//! [`crate::maps::map_frame`]); CSV also in pixels and image-frame millimetres. The yaw of a
//! waypoint is the direction of the leg leaving it in the map frame (the last waypoint keeps the
//! arriving leg's; a waypoint that repeats the previous one keeps its yaw); the first waypoint's is
//! the plan's start heading.
//!
//! `ros-path` is the YAML of a `nav_msgs/msg/Path` message, as `ros2 topic pub` and a ROS 2
//! node's YAML loader read it: `header` (`stamp`, `frame_id: map`) and `poses`, each a
//! `geometry_msgs/PoseStamped` with the yaw as a quaternion about z.
//!
//! GeoJSON: a `FeatureCollection` with the path as a `LineString` and the start as a `Point`.
//! Its coordinates are map-frame metres, not longitude and latitude: GIS tools read them as a
//! local, projected frame (the `frame` property says which).

use serde::{Deserialize, Serialize};

use crate::maps::map_frame::MAP_FRAME_ID;
use crate::planfile::{Leg, PlanFile};

/// Decimal places of metres in the exports (a micrometre).
const DECIMALS: i32 = 6;

fn round(v: f64) -> f64 {
    crate::planfile::round_to(v, DECIMALS)
}

/// The map-frame yaw of each waypoint, radians (see the module docs).
pub fn yaws(plan: &PlanFile) -> Vec<f64> {
    let m = plan.points_m();
    let n = m.len();
    let dir = |i: usize| -> Option<f64> {
        let (a, b) = (m[i], m[i + 1]);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        (dx != 0.0 || dy != 0.0).then(|| dy.atan2(dx))
    };
    let mut out = Vec::with_capacity(n);
    let start =
        plan.start_yaw_deg.map(f64::to_radians).or_else(|| (0..n.saturating_sub(1)).find_map(dir));
    let mut last = start.unwrap_or(0.0);
    for i in 0..n {
        let y = if i == 0 {
            last
        } else if i + 1 < n {
            dir(i).unwrap_or(last)
        } else {
            dir(i - 1).unwrap_or(last)
        };
        out.push(y);
        last = y;
    }
    out
}

/// CSV: `index, leg, x_px, y_px, x_mm, y_mm, x_m, y_m, yaw_deg` (`leg`: the kind of the leg
/// arriving at the waypoint, `start` for the first).
pub fn to_csv(plan: &PlanFile) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    let _ =
        w.write_record(["index", "leg", "x_px", "y_px", "x_mm", "y_mm", "x_m", "y_m", "yaw_deg"]);
    let m = plan.points_m();
    let yaws = yaws(plan);
    for (i, px) in plan.waypoints_px.iter().enumerate() {
        let leg = match i.checked_sub(1).map(|j| plan.legs[j]) {
            None => "start",
            Some(Leg::Main) => "main",
            Some(Leg::Aux) => "aux",
        };
        let mm = plan.waypoints_mm[i];
        let _ = w.write_record([
            i.to_string(),
            leg.to_string(),
            px[0].to_string(),
            px[1].to_string(),
            mm[0].to_string(),
            mm[1].to_string(),
            round(m[i].0).to_string(),
            round(m[i].1).to_string(),
            crate::planfile::round_to(yaws[i].to_degrees().rem_euclid(360.0), 3).to_string(),
        ]);
    }
    // Writing records into a Vec cannot fail; the fields are UTF-8.
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}

/// `builtin_interfaces/Time`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds.
    pub nanosec: u32,
}

/// `std_msgs/Header`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Zero: the path is not tied to a time.
    pub stamp: Time,
    /// `map`.
    pub frame_id: String,
}

/// `geometry_msgs/Point`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Position {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// z, metres (0).
    pub z: f64,
}

/// `geometry_msgs/Quaternion`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

/// `geometry_msgs/Pose`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position.
    pub position: Position,
    /// Orientation (a rotation about z by the yaw).
    pub orientation: Quaternion,
}

/// `geometry_msgs/PoseStamped`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseStamped {
    /// Header.
    pub header: Header,
    /// Pose.
    pub pose: Pose,
}

/// `nav_msgs/Path`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RosPath {
    /// Header.
    pub header: Header,
    /// The waypoints with their yaw.
    pub poses: Vec<PoseStamped>,
}

impl RosPath {
    /// The path of `plan`.
    pub fn of(plan: &PlanFile) -> RosPath {
        let frame_id = plan.frame.clone().unwrap_or_else(|| MAP_FRAME_ID.to_string());
        let header = Header { stamp: Time::default(), frame_id };
        let poses = plan
            .points_m()
            .into_iter()
            .zip(yaws(plan))
            .map(|((x, y), yaw)| {
                let (s, c) = (yaw / 2.0).sin_cos();
                PoseStamped {
                    header: header.clone(),
                    pose: Pose {
                        position: Position { x: round(x), y: round(y), z: 0.0 },
                        orientation: Quaternion { x: 0.0, y: 0.0, z: round_q(s), w: round_q(c) },
                    },
                }
            })
            .collect();
        RosPath { header, poses }
    }
}

fn round_q(v: f64) -> f64 {
    crate::planfile::round_to(v, 9)
}

/// The `nav_msgs/Path` YAML of `plan`.
pub fn to_ros_path(plan: &PlanFile) -> String {
    // Serialising plain data cannot fail.
    serde_saphyr::to_string(&RosPath::of(plan)).unwrap_or_default()
}

/// The GeoJSON of `plan`.
pub fn to_geojson(plan: &PlanFile) -> String {
    let m: Vec<[f64; 2]> = plan.points_m().into_iter().map(|(x, y)| [round(x), round(y)]).collect();
    let frame = plan.frame.clone().unwrap_or_else(|| MAP_FRAME_ID.to_string());
    let yaw0 = yaws(plan).first().copied().unwrap_or(0.0);
    let doc = serde_json::json!({
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "properties": {
                    "kind": "path",
                    "frame": frame,
                    "units": "m",
                    "map": plan.map.path,
                    "length_m": plan.stats.length_mm / 1000.0,
                    "coverage_pct": plan.stats.coverage_pct,
                    "legs": plan.legs,
                },
                "geometry": { "type": "LineString", "coordinates": m },
            },
            {
                "type": "Feature",
                "properties": {
                    "kind": "start",
                    "frame": frame,
                    "yaw_deg": crate::planfile::round_to(yaw0.to_degrees().rem_euclid(360.0), 3),
                },
                "geometry": { "type": "Point", "coordinates": m.first().copied().unwrap_or_default() },
            },
        ],
    });
    let mut s = serde_json::to_string_pretty(&doc).unwrap_or_default();
    s.push('\n');
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An L-shaped path on a 100-row map at 50 mm/px, origin (1, 2, 0): right, a repeated
    /// waypoint, then up the image (map +y).
    fn plan() -> PlanFile {
        let px = vec![[10.0, 90.0], [30.0, 90.0], [30.0, 90.0], [30.0, 70.0]];
        let legs = vec![Leg::Main, Leg::Aux, Leg::Aux];
        PlanFile {
            frame: Some("map".into()),
            origin: Some([1.0, 2.0, 0.0]),
            ..super::super::fixture::l_shaped(px, legs, "m.yaml")
        }
    }

    #[test]
    fn yaws_follow_the_legs_in_the_map_frame() {
        let y: Vec<f64> = yaws(&plan()).iter().map(|r| r.to_degrees()).collect();
        // Right (map +x: 0°), the repeated waypoint keeps it, then up the image = map +y (90°).
        assert_eq!(y.len(), 4);
        assert!(y[0].abs() < 1e-9 && y[1].abs() < 1e-9, "{y:?}");
        assert!((y[2] - 90.0).abs() < 1e-9 && (y[3] - 90.0).abs() < 1e-9, "{y:?}");
    }

    #[test]
    fn ros_path_round_trips_and_is_in_the_map_frame() {
        let text = to_ros_path(&plan());
        assert!(text.contains("frame_id: map"), "{text}");
        let back: RosPath = serde_saphyr::from_str(&text).unwrap();
        assert_eq!(back, RosPath::of(&plan()));
        let p0 = back.poses[0].pose;
        // Pixel (10, 90) of 100 rows at 0.05 m: grid (0.5, 0.5) m, plus the origin.
        assert_eq!((p0.position.x, p0.position.y), (1.5, 2.5));
        let q = back.poses[3].pose.orientation;
        assert!((q.z * q.z + q.w * q.w - 1.0).abs() < 1e-9);
        assert!((2.0 * q.z.atan2(q.w) - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
        assert_eq!(back.poses.len(), 4);
    }

    #[test]
    fn csv_and_geojson() {
        let csv = to_csv(&plan());
        let mut r = csv::Reader::from_reader(csv.as_bytes());
        let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
        assert_eq!(rows.len(), 4);
        assert_eq!(&rows[0][1], "start");
        assert_eq!(&rows[1][1], "main");
        assert_eq!((&rows[3][6], &rows[3][7], &rows[3][8]), ("2.5", "3.5", "90"));
        let g: serde_json::Value = serde_json::from_str(&to_geojson(&plan())).unwrap();
        assert_eq!(g["type"], "FeatureCollection");
        let line = &g["features"][0]["geometry"];
        assert_eq!(line["type"], "LineString");
        assert_eq!(line["coordinates"][3], serde_json::json!([2.5, 3.5]));
        assert_eq!(g["features"][1]["geometry"]["coordinates"], serde_json::json!([1.5, 2.5]));
        assert_eq!(g["features"][0]["properties"]["legs"][0], "main");
    }
}
