//! `isoc send --localize` with an obstacle the map does not show (issue 24, item 3): a box of
//! 20 × 20 px stands on the plan's path on 02_003 (at the middle of its longest leg). The robot
//! (typical odometry errors, contact tolerance 0) must drive around it: no collision, and at
//! least 85 % of the plan's own coverage by the same judge (the executed coverage of the
//! plan's path on the map without the box).

use std::sync::atomic::AtomicBool;

use isoc_e2e::odometry::{plan_with_margin, robot_config, BODY_MM, MARGIN_MM};
use isoc_e2e::virtual_robot::{connect, VirtualRobot};
use isoc_host::cmd::send::load_mission;
use isoc_host::localisation::command::LocalizedSetup;
use isoc_host::planio::PlanFile;
use isoc_host::robot::{Link, LinkConfig};
use khepera_sim::map::MapImage;
use khepera_sim::model::OdometryError;
use khepera_sim::{Firmware, Pose};

/// The box's side, px (the issue's).
const BOX_PX: usize = 20;

struct Run {
    result: Result<String, String>,
    collisions: usize,
    executed_pct: f64,
    plan_pct: f64,
    box_px: (usize, usize),
}

fn drive_with_a_box(map_name: &str, seed: u64) -> Run {
    let dir = tempfile::tempdir().unwrap();
    let plan_path = plan_with_margin(map_name, dir.path());
    let map_path = isoc_e2e::map_path(map_name);
    let plan = PlanFile::load(&plan_path).expect("plan loads");
    let res = plan.resolution_mm_per_px;
    let wp: Vec<(f64, f64)> = plan.waypoints_mm.iter().map(|p| (p[0], p[1])).collect();
    // The middle of the plan's longest leg.
    let leg = wp
        .windows(2)
        .max_by(|a, b| {
            let l = |s: &[(f64, f64)]| (s[1].0 - s[0].0).hypot(s[1].1 - s[0].1);
            l(a).total_cmp(&l(b))
        })
        .expect("a leg");
    let mid = (0.5 * (leg[0].0 + leg[1].0) / res, 0.5 * (leg[0].1 + leg[1].1) / res);
    let x0 = (mid.0 - BOX_PX as f64 / 2.0).round() as usize;
    let y0 = (mid.1 - BOX_PX as f64 / 2.0).round() as usize;
    let real = isoc_host::mapio::load(&map_path).expect("map loads");
    let (w, h) = (real.width(), real.height());
    let in_box =
        |x: usize, y: usize| (x0..x0 + BOX_PX).contains(&x) && (y0..y0 + BOX_PX).contains(&y);
    let grey: Vec<u8> =
        (0..w * h).map(|i| if real.free()[i] && !in_box(i % w, i / w) { 255 } else { 0 }).collect();
    let world = MapImage::from_grey(w, h, &grey, res).expect("the map with the box");
    let start =
        Pose::from_degrees(plan.start_px[0] * res, plan.start_px[1] * res, plan.start_heading_deg);
    let fw = Firmware::new(robot_config(OdometryError::Typical, seed), Some(world.world()), start)
        .expect("the start is clear of the box");
    let robot = VirtualRobot::shared(fw);
    let (port, clock) = connect(&robot);
    let mut link = Link::new(port, "sim", clock, LinkConfig::default());
    let (p, m) = (plan_path.to_str().unwrap(), map_path.to_str().unwrap());
    let args = isoc_e2e::send_args(&[p, "--localize", "--map", m, "--port", "sim"]);
    let mission = load_mission(&args).expect("the plan passes the checks");
    let setup = LocalizedSetup::new(&args, &mission).expect("the map loads");
    let stop = AtomicBool::new(false);
    let result = setup
        .send(&mut link, &stop, &mut (), isoc_e2e::quiet())
        .map(|rep| isoc_host::localisation::command::done_text(&rep))
        .map_err(|e| e.to_string());
    let r = robot.borrow();
    let trace: Vec<(f64, f64)> = r.probe.trace.iter().map(|t| (t.x_mm, t.y_mm)).collect();
    let s = (start.x_mm, start.y_mm);
    let judge = |path: &[(f64, f64)]| {
        isoc_e2e::executed_coverage(&real, &real, res, path, s, BODY_MM, MARGIN_MM).0
    };
    Run {
        result,
        collisions: r.probe.collisions.len(),
        executed_pct: judge(&trace),
        plan_pct: judge(&wp),
        box_px: (x0, y0),
    }
}

#[test]
fn a_box_the_map_lacks_on_02_003_is_driven_around() {
    let run = drive_with_a_box("02_003__300x300.png", 1);
    eprintln!(
        "box at {:?} px: {:?}; {} collisions; executed {:.2} % against the plan's {:.2} %",
        run.box_px, run.result, run.collisions, run.executed_pct, run.plan_pct
    );
    assert_eq!(run.collisions, 0, "{:?}", run.result);
    let done = run.result.as_ref().expect("the mission completes around the box");
    assert!(done.contains("ways around driven"), "{done}");
    assert!(
        run.executed_pct >= 0.85 * run.plan_pct,
        "{:.2} % of the plan's {:.2} %",
        run.executed_pct,
        run.plan_pct
    );
}
