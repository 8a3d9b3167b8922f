//! On-board planning of the paper's 640 x 640 laboratory map (03_001), sent to the simulated
//! robot in `Q` frames: the robot plans exactly the path `isoc plan` plans for the same map,
//! robot and start, and the planning step allocates nothing (a counting global allocator around
//! the frame that triggers it, after a negative control). `harness = false`: the test harness
//! allocates on its own threads.

use isoc_core::grid::bitplane::{plane_words, BitPlane, BitPlaneMut};
use isoc_core::plan::{plan, PlanParams, Waypoint};
use isoc_core::workspace::{Workspace, WorkspaceLayout};
use isoc_test_support::counted;
use khepera_protocol::frame::{
    encode_q_line, packed_len, set_cell, Envelope, MapFrames, MapHeader, MAX_Q_LINE,
};
use khepera_sim::onboard::OnBoardBuffers;
use khepera_sim::{Firmware, FirmwareConfig, Pose};

#[global_allocator]
static GLOBAL: isoc_test_support::Counting = isoc_test_support::Counting;

const MM_PER_PX: f32 = 7.65;
const ROBOT_PX: f32 = 17.0;

fn host_plan(
    words: &[u64],
    w: usize,
    h: usize,
    start: Option<isoc_core::Point>,
) -> (isoc_core::plan::PlanSummary, Vec<Waypoint>) {
    let map = BitPlane::new(w, h, words).unwrap();
    let layout = WorkspaceLayout::for_map(w, h, ROBOT_PX);
    let mut arena = vec![0u64; layout.arena_words()];
    let mut ws = Workspace::new(&layout, &mut arena).unwrap();
    let mut out = vec![Waypoint::default(); layout.max_waypoints];
    let params = PlanParams { robot_width_px: ROBOT_PX, start, ..PlanParams::default() };
    let s = plan(&map, &params, &mut ws, &mut out).expect("host plan");
    out.truncate(s.waypoints);
    (s, out)
}

fn main() {
    let (b, n) = counted(|| Box::new(5u32));
    assert_eq!(*b, 5);
    assert!(n >= 1, "counting allocator is not live");

    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../maps/03_001__640x640.png");
    let img = image::open(path).expect("map").to_luma8();
    let (w, h) = (img.width() as usize, img.height() as usize);
    let mut words = vec![0u64; plane_words(w, h)];
    let mut bits = vec![0u8; packed_len(w as u16, h as u16)];
    {
        let mut p = BitPlaneMut::new(w, h, &mut words).unwrap();
        for (x, y, px) in img.enumerate_pixels() {
            let free = px.0[0] >= 128;
            p.set(x as i32, y as i32, free);
            if !free {
                set_cell(&mut bits, w as u16, x as u16, y as u16, true);
            }
        }
    }
    // `isoc plan`'s default start, then the same plan with that start given explicitly (what the
    // map header carries)
    let (s0, _) = host_plan(&words, w, h, None);
    let (sx, sy) = s0.start.pixel();
    let start = isoc_core::Point::pixel_centre(sx as usize, sy as usize);
    let (s1, want) = host_plan(&words, w, h, Some(start));

    let header = MapHeader {
        map_id: 9,
        width: w as u16,
        height: h as u16,
        resolution_mm: MM_PER_PX,
        robot_width_mm: ROBOT_PX * MM_PER_PX,
        start_x: sx as u16,
        start_y: sy as u16,
        start_heading_rad: 0.0,
    };
    let lines: Vec<Vec<u8>> = MapFrames::new(header, &bits)
        .unwrap()
        .enumerate()
        .map(|(i, body)| {
            let mut buf = vec![0u8; MAX_Q_LINE + 1];
            let n = encode_q_line(&Envelope::new(i as u16, body), &mut buf).unwrap();
            buf.truncate(n);
            buf
        })
        .collect();
    let mut buffers = OnBoardBuffers::new();
    let pose =
        Pose::from_degrees(f64::from(start.x * MM_PER_PX), f64::from(start.y * MM_PER_PX), 0.0);
    let mut fw =
        Firmware::with_onboard(FirmwareConfig::default(), None, pose, buffers.memory()).unwrap();
    let mut reply = vec![0u8; 256];
    let mut now = 0u64;
    let send = |fw: &mut Firmware, line: &[u8], now: &mut u64, reply: &mut [u8]| -> usize {
        let mut done = 0;
        let mut got = 0;
        for _ in 0..100_000 {
            let r = fw.poll(*now, &line[done..], &mut reply[got..], &mut ());
            done += r.consumed;
            got += r.written;
            if done == line.len() && got >= 2 && reply[got - 1] == b'\n' {
                return got;
            }
            *now += 1_000;
        }
        panic!("no reply to a Q line");
    };
    let (last, rest) = lines.split_last().unwrap();
    for l in rest {
        let n = send(&mut fw, l, &mut now, &mut reply);
        assert!(reply[..n].starts_with(b"q,ok"), "{}", String::from_utf8_lossy(&reply[..n]));
    }
    // the last frame commits the map: the robot plans it and compiles the mission
    let (n, allocs) = counted(|| send(&mut fw, last, &mut now, &mut reply));
    let text = String::from_utf8_lossy(&reply[..n]).to_string();
    assert!(text.starts_with("q,done"), "{text}");
    assert_eq!(allocs, 0, "on-board planning allocated {allocs} times");
    let got = &buffers.planner().waypoints()[..want.len()];
    assert_eq!(s1.waypoints, want.len());
    assert!(got.iter().zip(&want).all(|(a, b)| a == b), "on-board plan differs from isoc plan");
    println!(
        "onboard_640: {} waypoints, {:.0} px, coverage {:.2} %, identical to the host plan; 0 allocations while planning",
        want.len(),
        s1.stats.length_px,
        s1.stats.coverage_pct
    );
    println!("1 passed, 0 failed");
}
