//! A ROS `map_server` map end to end: the plan in the map frame (origin and yaw applied as
//! map_server defines them, to a micrometre), starts given in metres, unknown cells as
//! obstacles or free, and the exports other tools read.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use image::{GrayImage, Luma};
use isoc_host::checker;
use isoc_host::maps;
use isoc_host::planfile::export::RosPath;
use isoc_host::planfile::PlanFile;

fn isoc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_isoc")).args(args).output().expect("run isoc")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

const RES_M: f64 = 0.05;
const ORIGIN: [f64; 3] = [3.25, -7.5, std::f64::consts::FRAC_PI_6];
const W: u32 = 200;
const H: u32 = 120;

/// A 200 x 120 room (walls 3 px) with a 20 x 20 patch of unknown grey (205, as map_saver
/// writes it) in the middle, at 0.05 m/px, origin (3.25, -7.5, 30°).
fn ros_map(dir: &Path) -> PathBuf {
    let img = GrayImage::from_fn(W, H, |x, y| {
        let inside = (3..W - 3).contains(&x) && (3..H - 3).contains(&y);
        let unknown = (90..110).contains(&x) && (50..70).contains(&y);
        Luma([if unknown {
            205
        } else if inside {
            254
        } else {
            0
        }])
    });
    img.save(dir.join("lab.pgm")).unwrap();
    let yaml = dir.join("lab.yaml");
    std::fs::write(
        &yaml,
        format!(
            "image: lab.pgm\nmode: trinary\nresolution: {RES_M}\norigin: [{}, {}, {}]\nnegate: 0\n\
             occupied_thresh: 0.65\nfree_thresh: 0.196\n",
            ORIGIN[0], ORIGIN[1], ORIGIN[2]
        ),
    )
    .unwrap();
    yaml
}

/// map_server's definition, written out here apart from the code under test: image pixel
/// (px, py) is grid point (px s, (H - py) s); the grid is rotated by yaw about the origin.
fn to_map(px: f64, py: f64) -> (f64, f64) {
    let (gx, gy) = (px * RES_M, (f64::from(H) - py) * RES_M);
    let (s, c) = ORIGIN[2].sin_cos();
    (ORIGIN[0] + c * gx - s * gy, ORIGIN[1] + s * gx + c * gy)
}

fn plan(yaml: &Path, out: &Path, extra: &[&str]) -> PlanFile {
    let mut args = vec!["plan", yaml.to_str().unwrap(), "-w", "0.85m", "-o", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = isoc(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    PlanFile::load(out).unwrap()
}

#[test]
fn waypoints_in_the_map_frame_round_trip_to_a_micrometre() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = ros_map(dir.path());
    let p = plan(&yaml, &dir.path().join("p.json"), &[]);
    assert_eq!(p.frame.as_deref(), Some("map"));
    assert_eq!(p.origin, Some(ORIGIN));
    assert_eq!(p.robot_width_px, 17.0);
    let m = p.waypoints_m.as_ref().unwrap();
    assert_eq!(m.len(), p.waypoints_px.len());
    let frame = p.map_frame();
    for (px, wm) in p.waypoints_px.iter().zip(m) {
        let want = to_map(px[0], px[1]);
        assert!(
            (wm[0] - want.0).abs() < 1e-6 && (wm[1] - want.1).abs() < 1e-6,
            "{px:?}: {wm:?} vs {want:?}"
        );
        // And back: the metres name the same point of the image, to a micrometre.
        let back = frame.to_pixel((wm[0], wm[1]));
        assert!((back.0 - px[0]).abs() * RES_M < 1e-6 && (back.1 - px[1]).abs() * RES_M < 1e-6);
    }
    let s = p.start_m.unwrap();
    let want = to_map(p.start_px[0], p.start_px[1]);
    assert!((s[0] - want.0).abs() < 1e-6 && (s[1] - want.1).abs() < 1e-6);
    // The start heading in the map frame: the yaw minus the image heading.
    let yaw = (ORIGIN[2].to_degrees() - p.start_heading_deg).rem_euclid(360.0);
    assert!((p.start_yaw_deg.unwrap() - yaw).abs() < 1e-3);
}

#[test]
fn a_start_in_metres_is_the_same_pixel() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = ros_map(dir.path());
    // Pixel (40.5, 30.5), in the map frame.
    let (x, y) = to_map(40.5, 30.5);
    let start = format!("{x:.6}m,{y:.6}m");
    let p = plan(&yaml, &dir.path().join("p.json"), &["--start", &start]);
    assert!(
        (p.start_px[0] - 40.5).abs() < 1e-3 && (p.start_px[1] - 30.5).abs() < 1e-3,
        "{:?}",
        p.start_px
    );
    let s = p.start_m.unwrap();
    assert!((s[0] - x).abs() < 2e-6 && (s[1] - y).abs() < 2e-6, "{s:?}");
    // Outside the map, in metres: refused with the pixel it lands on.
    let o = isoc(&["plan", yaml.to_str().unwrap(), "-w", "0.85m", "--start", "-50m,0m"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("outside the map") && stderr(&o).contains("map frame"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn unknown_cells_are_obstacles_unless_freed() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = ros_map(dir.path());
    let map = maps::load(&yaml).unwrap();
    assert_eq!(map.unknown_px(), 400);
    assert!(!map.is_free(100, 60) && map.is_unknown(100, 60));
    let out = dir.path().join("p.json");
    let o = isoc(&["plan", yaml.to_str().unwrap(), "-w", "0.85m"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("400 px, planned as obstacles"), "{}", stdout(&o));
    let p = plan(&yaml, &out, &[]);
    assert_eq!(p.unknown_cells.as_deref(), Some("obstacle"));
    // The path keeps its distance from the unknown patch like from any obstacle.
    let rep = checker::check(&map, 17.0, 0.0, &p.points_px());
    assert!(rep.collision_free(), "{rep:?}");
    // --unknown free: the patch is planned through and covered.
    let p = plan(&yaml, &out, &["--unknown", "free"]);
    assert_eq!(p.unknown_cells.as_deref(), Some("free"));
    let freed = map.with_unknown_free();
    let rep = checker::check(&freed, 17.0, 0.0, &p.points_px());
    assert!(rep.collision_free() && rep.coverage_pct >= 99.5, "{rep:?}");
    assert_eq!(p.stats.free_px, freed.free_px() as u64);
    let o = isoc(&["plan", yaml.to_str().unwrap(), "-w", "0.85m", "--unknown", "free"]);
    assert!(stdout(&o).contains("planned as free space"), "{}", stdout(&o));
}

#[test]
fn exports_for_ros_and_gis() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = ros_map(dir.path());
    let json = dir.path().join("p.json");
    let p = plan(&yaml, &json, &[]);
    let path_yaml = dir.path().join("path.yaml");
    let o = isoc(&[
        "export",
        json.to_str().unwrap(),
        "--format",
        "ros-path",
        "-o",
        path_yaml.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let ros: RosPath =
        serde_saphyr::from_str(&std::fs::read_to_string(&path_yaml).unwrap()).unwrap();
    assert_eq!(ros.header.frame_id, "map");
    assert_eq!(ros.poses.len(), p.waypoints_px.len());
    for (pose, px) in ros.poses.iter().zip(&p.waypoints_px) {
        let want = to_map(px[0], px[1]);
        assert!(
            (pose.pose.position.x - want.0).abs() < 1e-6
                && (pose.pose.position.y - want.1).abs() < 1e-6
        );
        let q = pose.pose.orientation;
        assert!((q.z * q.z + q.w * q.w - 1.0).abs() < 1e-6 && q.x == 0.0 && q.y == 0.0);
    }
    // A pose's yaw points along the leg leaving it, in the map frame.
    let (a, b) = (&ros.poses[1].pose, &ros.poses[2].pose);
    let dir_yaw = (b.position.y - a.position.y).atan2(b.position.x - a.position.x);
    let yaw = 2.0 * a.orientation.z.atan2(a.orientation.w);
    let d = (yaw - dir_yaw).rem_euclid(std::f64::consts::TAU);
    assert!(!(1e-5..=std::f64::consts::TAU - 1e-5).contains(&d), "{yaw} vs {dir_yaw}");

    let o = isoc(&["export", json.to_str().unwrap(), "-f", "geojson"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let g: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let coords = g["features"][0]["geometry"]["coordinates"].as_array().unwrap();
    assert_eq!(coords.len(), p.waypoints_px.len());

    let o = isoc(&["export", json.to_str().unwrap(), "-f", "csv"]);
    let csv = stdout(&o);
    assert!(csv.starts_with("index,leg,x_px,y_px,x_mm,y_mm,x_m,y_m,yaw_deg\n"), "{csv}");
    assert_eq!(csv.lines().count(), p.waypoints_px.len() + 1);

    // The plan being read is never written over; a missing mission is refused.
    let before = std::fs::read(&json).unwrap();
    let o = isoc(&["export", json.to_str().unwrap(), "-f", "csv", "-o", json.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("refusing to write -o"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&json).unwrap(), before);
    let o = isoc(&["export", json.to_str().unwrap(), "-f", "csv", "--mission", "2"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("the plan has 1 mission"), "{}", stderr(&o));
}

#[test]
fn ros_modes_scale_and_raw() {
    let dir = tempfile::tempdir().unwrap();
    // Raw: values are occupancy percent; 0 free, 100 occupied, 255 unknown.
    let img = GrayImage::from_fn(60, 40, |x, y| {
        let inside = (2..58).contains(&x) && (2..38).contains(&y);
        Luma([if x >= 50 && inside {
            255
        } else if inside {
            0
        } else {
            100
        }])
    });
    img.save(dir.path().join("raw.pgm")).unwrap();
    let yaml = dir.path().join("raw.yaml");
    std::fs::write(
        &yaml,
        "image: raw.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nmode: raw\nnegate: 0\n",
    )
    .unwrap();
    let m = maps::load(&yaml).unwrap();
    assert_eq!((m.free_px(), m.unknown_px()), (48 * 36, 8 * 36));
    // The same image as trinary: 0 is black, occupied; 255 free; 100 occupied.
    std::fs::write(&yaml, "image: raw.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nmode: trinary\n")
        .unwrap();
    let m = maps::load(&yaml).unwrap();
    // The border (100: p = 0.61, between the thresholds) is unknown in trinary.
    assert_eq!((m.free_px(), m.unknown_px()), (8 * 36, 60 * 40 - 56 * 36));
}
