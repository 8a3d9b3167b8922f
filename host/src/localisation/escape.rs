//! A way out of the unseen ground: a robot that stands where a way around may not start (a mark
//! seen late lies within the body's diameter of it, so the ground around that mark the sensors
//! have not yet seen free, [`super::unseen`], covers its own spot) leaves it in steps that the
//! sensors check as it goes.
//!
//! # Why
//! A way around ([`super::detour::way_around`]) keeps the body's radius and the margin to the
//! planning map (the marks and the unseen ground, dilated by 3σ of the estimate). The robot's own
//! disc is carved less 3σ and then dilated by 3σ, so beside a mark seen late it stands 20-70 mm
//! from that ground against the 77 mm a way keeps; from there `way_around` finds no way, and
//! every later corner is left out from the same spot.
//!
//! # The rule
//! Each step ([`super::mission`]): the point [`way_out`] picks, turn to face it, look into the
//! gaps between the rays (the scan to either side), read, and carve what the rays see free; then
//! drive straight at most the least of
//! - a body's radius (then read again);
//! - the guard's free travel of that stop's forward readings ([`super::guard::free_travel`])
//!   less the stopping distance at top speed ([`super::guard::stopping_mm`]);
//! - the body rule on the planning map ([`step_limit`]): no pixel of it not seen free (or
//!   occupied) comes within the body's radius and 3σ of the piece's drift, except those within
//!   the ring around the robot that the estimate cannot resolve (its own disc, carved less 3σ and
//!   dilated by 3σ): that ring is the stop's readings' word, the guard's free travel;
//! - never nearer to a mapped or marked obstacle than the robot stands, nor nearer than the body
//!   and 3σ of the estimate and of the drift where it stands farther ([`real_limit`]);
//!
//! until the robot stands where the way around's rule holds ([`holds`]). It never drives into
//! ground the planning map holds occupied beyond that ring.

use std::f64::consts::FRAC_1_SQRT_2;

use super::range_map::RangeMap;

/// Steps of a way out before it gives up: the unseen ground reaches the body's diameter from a
/// mark, a robot inside it is at most that from its edge, two steps of a body's radius; the rest
/// leaves room for steps the readings cut short.
pub const MAX_ESCAPE_STEPS: usize = 8;

/// The centre of the pixel holding `p` (mm), `None` outside the map.
fn pixel_centre(map: &RangeMap, p: (f64, f64)) -> Option<(f64, f64)> {
    let s = map.mm_per_px();
    let (w, h) = (map.map().width() as f64, map.map().height() as f64);
    let (c, r) = ((p.0 / s).floor(), (p.1 / s).floor());
    (c >= 0.0 && r >= 0.0 && c < w && r < h).then_some(((c + 0.5) * s, (r + 0.5) * s))
}

/// Does the way around's rule hold at `p` (its pixel keeps `need_mm` and half a diagonal, as
/// [`super::detour::way_around`] asks of every pixel it steps on)?
pub fn holds(plan: &RangeMap, p: (f64, f64), need_mm: f64) -> bool {
    pixel_centre(plan, p)
        .is_some_and(|c| plan.clearance_mm(c.0, c.1) >= need_mm + plan.mm_per_px() * FRAC_1_SQRT_2)
}

/// The nearest point within `search_mm` of `here` where [`holds`] holds on `plan`, and to which
/// the straight from `here` keeps what [`real_limit`] asks on `real` and what [`step_limit`]
/// asks on `plan` (beyond `near_mm`) over its whole length; else the nearest one where only
/// `real` is kept (the readings of the way there may carve the rest). `None` if none.
pub fn way_out(
    plan: &RangeMap,
    real: &RangeMap,
    here: (f64, f64),
    (need_mm, body_mm, near_mm): (f64, f64, f64),
    search_mm: f64,
) -> Option<(f64, f64)> {
    let s = plan.mm_per_px();
    let (w, h) = (plan.map().width() as i64, plan.map().height() as i64);
    let k = (search_mm / s).ceil() as i64;
    let (c0, r0) = ((here.0 / s).floor() as i64, (here.1 / s).floor() as i64);
    let mut cands: Vec<(f64, (f64, f64))> = Vec::new();
    for r in (r0 - k).max(0)..=(r0 + k).min(h - 1) {
        for c in (c0 - k).max(0)..=(c0 + k).min(w - 1) {
            let p = ((c as f64 + 0.5) * s, (r as f64 + 0.5) * s);
            let d = (p.0 - here.0).hypot(p.1 - here.1);
            if d <= search_mm && d >= s && holds(plan, p, need_mm) {
                cands.push((d, p));
            }
        }
    }
    cands.sort_by(|a, b| a.0.total_cmp(&b.0));
    let dir = |p: (f64, f64), d: f64| ((p.0 - here.0) / d, (p.1 - here.1) / d);
    let reals = |&&(d, p): &&(f64, (f64, f64))| real_limit(real, here, dir(p, d), body_mm, d) >= d;
    let full = cands
        .iter()
        .filter(reals)
        .find(|&&(d, p)| step_limit(plan, here, dir(p, d), body_mm, near_mm, d) >= d);
    full.or_else(|| cands.iter().find(reals)).map(|&(_, p)| p)
}

/// How far the body's centre may go from `here` along the unit direction `d` (at most `max_mm`)
/// before it comes within `body_mm` of a square the planning map holds occupied, leaving out
/// the squares within `near_mm` of `here` (the module notes), mm. A square is kept whole: the
/// distance is to its centre less half a diagonal. Squares behind the robot (or beside it) only
/// move away.
pub fn step_limit(
    plan: &RangeMap,
    here: (f64, f64),
    d: (f64, f64),
    body_mm: f64,
    near_mm: f64,
    max_mm: f64,
) -> f64 {
    let s = plan.mm_per_px();
    let rr = body_mm + s * FRAC_1_SQRT_2;
    let (w, h) = (plan.map().width() as i64, plan.map().height() as i64);
    let end = (here.0 + max_mm * d.0, here.1 + max_mm * d.1);
    let (x0, x1) = (here.0.min(end.0) - rr, here.0.max(end.0) + rr);
    let (y0, y1) = (here.1.min(end.1) - rr, here.1.max(end.1) + rr);
    let free = plan.map().free();
    let mut limit = max_mm;
    let (c0, c1) = (((x0 / s).floor() as i64).max(0), ((x1 / s).ceil() as i64).min(w - 1));
    let (r0, r1) = (((y0 / s).floor() as i64).max(0), ((y1 / s).ceil() as i64).min(h - 1));
    for r in r0..=r1 {
        for c in c0..=c1 {
            if free[(r * w + c) as usize] {
                continue;
            }
            let q = ((c as f64 + 0.5) * s - here.0, (r as f64 + 0.5) * s - here.1);
            if q.0.hypot(q.1) <= near_mm {
                continue;
            }
            let t = q.0 * d.0 + q.1 * d.1;
            let lateral = (q.0 * d.1 - q.1 * d.0).abs();
            if t > 0.0 && lateral < rr {
                limit = limit.min((t - (rr * rr - lateral * lateral).sqrt()).max(0.0));
            }
        }
    }
    limit
}

/// How far from `here` along the unit direction `d` (at most `max_mm`, in half pixels) the
/// centre keeps, on `real` (the map and the marks), `body_mm` or, where it stands nearer, never
/// less than it stands, mm.
pub fn real_limit(
    real: &RangeMap,
    here: (f64, f64),
    d: (f64, f64),
    body_mm: f64,
    max_mm: f64,
) -> f64 {
    let step = 0.5 * real.mm_per_px();
    let keep = body_mm.min(real.clearance_mm(here.0, here.1));
    let mut t = 0.0;
    while t < max_mm {
        let next = (t + step).min(max_mm);
        if real.clearance_mm(here.0 + next * d.0, here.1 + next * d.1) < keep {
            return t;
        }
        t = next;
    }
    max_mm
}

#[cfg(test)]
mod tests {
    use super::super::range_map::test_room;
    use super::*;

    #[test]
    fn the_body_rule_stops_short_of_what_lies_ahead_and_ignores_what_lies_behind() {
        // The pillar of the test room spans x 1250-1550 mm, y 500-800 mm.
        let m = test_room();
        // 200 mm west of its face, facing it: the body (65 mm) touches at 135 mm, less half a
        // diagonal of a square.
        let l = step_limit(&m, (1050.0, 650.0), (1.0, 0.0), 65.0, 0.0, 500.0);
        assert!((l - (135.0 - 5.0 * FRAC_1_SQRT_2)).abs() < 2.6, "{l}");
        // Facing away from it: nothing ahead within the room's width.
        assert_eq!(step_limit(&m, (1050.0, 650.0), (-1.0, 0.0), 65.0, 0.0, 500.0), 500.0);
        // A square within `near_mm` is the readings' word, not this rule's.
        let l = step_limit(&m, (1190.0, 650.0), (1.0, 0.0), 65.0, 0.0, 100.0);
        assert_eq!(l, 0.0);
        let l = step_limit(&m, (1190.0, 650.0), (0.0, 1.0), 65.0, 80.0, 100.0);
        assert!(l > 0.0, "{l}");
    }

    #[test]
    fn the_way_out_leads_to_where_the_way_around_may_start_and_never_nearer_to_a_wall() {
        let m = test_room();
        let need = 77.0;
        // 20 mm from the pillar's west face: the rule does not hold there.
        let here = (1230.0, 650.0);
        assert!(!holds(&m, here, need));
        let out = way_out(&m, &m, here, (need, 70.0, 0.0), 300.0).expect("a way out");
        assert!(holds(&m, out, need));
        // West, away from the face, and no nearer to it on the way.
        assert!(out.0 < here.0, "{out:?}");
        let d = (out.0 - here.0).hypot(out.1 - here.1);
        let dir = ((out.0 - here.0) / d, (out.1 - here.1) / d);
        assert!(real_limit(&m, here, dir, 70.0, d) >= d);
        // Walled in (inside the pillar's ring with no room): none within a pixel's search.
        assert!(way_out(&m, &m, here, (need, 70.0, 0.0), 5.0).is_none());
    }
}
