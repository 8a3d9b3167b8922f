//! The regions of a map a robot can reach, to say what a plan leaves out.
//!
//! The planner covers one region of the configuration space (the c-space pixels the start
//! reaches by exactly clear steps: [`isoc_core::grid::cspace::ClearSteps`]); a band of unknown cells or a narrow door can split a map into several, and the
//! rest of the free space is then silently "unreachable". This survey finds every region with
//! the core's own c-space, region and coverable-set code (so a start it suggests is one the
//! planner accepts, and the start region's figure equals the plan's `coverable_px`), and how
//! much of the free space each one lets the robot cover.
//!
//! *Coverable* space of a region: free pixels whose centre is within w/2 of the centre of one
//! of its c-space pixels (but what only the cusps of the clearance boundary along oblique walls
//! reach: [`isoc_core::completion::coverage::coverable_in_place`], the planner's own definition); of the
//! map: the same for the whole c-space (the union). Two regions' coverable sets may overlap
//! along the wall between them.
//!
//! *Memory*: four bit planes of the map (free, c-space, robust c-space, marks), the obstacles as
//! runs (the steps' exact tests) and a copy of the free plane per count.

use isoc_core::completion::coverage::{coverable_in_place, staircase_ripple};
use isoc_core::grid::bitplane::{words_per_row, BitPlane, BitPlaneMut};
use isoc_core::grid::cspace::{build_cspace, ClearSteps};
use isoc_core::grid::flood::{SeedStack, FLOOD_STACK};
use isoc_core::grid::obstacles::{count_obstacle_runs, obstacle_index_words, Obstacles, Run};
use isoc_core::grid::regions::{extract_region, find_regions, MAX_REGIONS};

use crate::maps::Map;

/// Share of the coverable free space below which a plan of one region is reported as leaving
/// regions out, percent.
pub const LEFT_OUT_REPORT_PCT: f64 = 99.0;

/// One region of the c-space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Region {
    /// Its top-most, then left-most c-space pixel (where the planner starts by default).
    pub seed_px: (i32, i32),
    /// A start inside it that `isoc plan --start` accepts: the seed pixel's centre.
    pub start_px: (f64, f64),
    /// C-space pixels (robot centre positions).
    pub cspace_px: u64,
    /// Free pixels a robot in it can cover.
    pub coverable_px: u64,
}

/// Every region of a map for one robot width.
#[derive(Clone, Debug, PartialEq)]
pub struct Survey {
    /// The regions, most coverable space first (at most [`MAX_REGIONS`]: the largest).
    pub regions: Vec<Region>,
    /// Number of regions in all (more than `regions.len()` when there are over
    /// [`MAX_REGIONS`]).
    pub count: u32,
    /// Free pixels some region can cover.
    pub coverable_px: u64,
}

impl Survey {
    /// The index in [`Self::regions`] of the region holding the image-frame point `p`.
    pub fn region_of(
        &self,
        map: &Map,
        robot_width_px: f64,
        margin_px: f64,
        p: (f64, f64),
    ) -> Option<usize> {
        if !(p.0 >= 0.0 && p.1 >= 0.0) {
            return None;
        }
        let (x, y) = (p.0.floor() as i32, p.1.floor() as i32);
        let mut planes = Planes::new(map, robot_width_px, margin_px);
        if !planes.cspace().get(x, y) {
            return None;
        }
        let mut mark_w = vec![0u64; planes.words];
        let mut mark = BitPlaneMut::new(map.width(), map.height(), &mut mark_w)?;
        let mut seeds = vec![0u64; FLOOD_STACK];
        let mut stack = SeedStack::new(&mut seeds);
        planes.with_steps(|cspace, steps| {
            extract_region(cspace, steps, (x, y), &mut mark, &mut stack);
        })?;
        self.regions.iter().position(|r| mark.get(r.seed_px.0, r.seed_px.1))
    }

    /// The share of the coverable space that region `i` holds, percent.
    pub fn share_pct(&self, i: usize) -> f64 {
        if self.coverable_px == 0 {
            return 0.0;
        }
        self.regions
            .get(i)
            .map_or(0.0, |r| r.coverable_px as f64 * 100.0 / self.coverable_px as f64)
    }
}

/// The map's free plane and the robot's c-space, as the core builds them.
struct Planes {
    width: usize,
    height: usize,
    words: usize,
    free: Vec<u64>,
    cspace: Vec<u64>,
    /// The c-space pixels that clear the obstacles by the staircase ripple more than needed.
    robust: Vec<u64>,
    body: f32,
    ripple: f32,
    clearance: f32,
    /// The obstacles' runs and their index (the planner's exact geometry, for the steps).
    runs: Vec<Run>,
    index: Vec<u32>,
}

impl Planes {
    fn new(map: &Map, robot_width_px: f64, margin_px: f64) -> Self {
        let (width, height) = (map.width(), map.height());
        let free = map.to_plane_words();
        let words = free.len();
        let clearance = (robot_width_px / 2.0 + margin_px.max(0.0)) as f32;
        let ripple = staircase_ripple(clearance);
        let mut cspace = vec![0u64; words];
        let mut robust = vec![0u64; words];
        if let Some(f) = BitPlane::new(width, height, &free) {
            if let Some(mut c) = BitPlaneMut::new(width, height, &mut cspace) {
                build_cspace(&f, clearance, &mut c);
            }
            if let Some(mut c) = BitPlaneMut::new(width, height, &mut robust) {
                build_cspace(&f, clearance + ripple, &mut c);
            }
        }
        let body = (robot_width_px / 2.0) as f32;
        let (runs, index) = match BitPlane::new(width, height, &free) {
            Some(f) => (
                vec![Run::default(); count_obstacle_runs(&f)],
                vec![0; obstacle_index_words(width, height)],
            ),
            None => (Vec::new(), Vec::new()),
        };
        Planes { width, height, words, free, cspace, robust, body, ripple, clearance, runs, index }
    }

    fn cspace(&self) -> BitPlane<'_> {
        BitPlane::new(self.width, self.height, &self.cspace).expect("sized for the map")
    }

    /// `f` with the c-space and the planner's steps between its pixels (`None` if the map's
    /// obstacles cannot be indexed).
    fn with_steps<R>(&mut self, f: impl FnOnce(&BitPlane, &ClearSteps) -> R) -> Option<R> {
        let (w, h) = (self.width, self.height);
        let free = BitPlane::new(w, h, &self.free)?;
        let obstacles = Obstacles::build(&free, &mut self.index, &mut self.runs).ok()?;
        let cspace = BitPlane::new(w, h, &self.cspace)?;
        let steps =
            ClearSteps { cspace: &cspace, obstacles: &obstacles, clearance: self.clearance };
        Some(f(&cspace, &steps))
    }

    /// The coverable pixels of the c-space pixels in `region` (a subset of the c-space).
    fn count_coverable(&self, region: &BitPlane) -> u64 {
        let mut robust = self.robust.clone();
        for (r, g) in robust.iter_mut().zip(region.words()) {
            *r &= *g;
        }
        let mut cover = self.free.clone();
        let (Some(robust), Some(mut cover)) = (
            BitPlane::new(self.width, self.height, &robust),
            BitPlaneMut::new(self.width, self.height, &mut cover),
        ) else {
            return 0;
        };
        let mut row = vec![0u64; words_per_row(self.width)];
        coverable_in_place(&mut cover, region, &robust, self.body, self.ripple, &mut row)
    }
}

/// Surveys the regions of `map` (as planned: speck filter and unknown cells applied) for a
/// robot `robot_width_px` wide keeping `margin_px` from the obstacles.
pub fn survey(map: &Map, robot_width_px: f64, margin_px: f64) -> Survey {
    let (w, h) = (map.width(), map.height());
    let mut planes = Planes::new(map, robot_width_px, margin_px);
    let coverable_px = planes.count_coverable(&planes.cspace());

    let mut mark_w = vec![0u64; planes.words];
    let Some(mut mark) = BitPlaneMut::new(w, h, &mut mark_w) else {
        return Survey { regions: Vec::new(), count: 0, coverable_px };
    };
    let mut seeds = vec![0u64; FLOOD_STACK];
    let mut stack = SeedStack::new(&mut seeds);
    // every region's pixels, filled by the planner's steps, then their coverable counts
    let mut found_regions = Vec::new();
    let count = planes.with_steps(|cspace, steps| {
        let found = find_regions(cspace, steps, &mut mark, &mut stack);
        for r in found.largest.iter().take(MAX_REGIONS) {
            let area = extract_region(cspace, steps, r.seed, &mut mark, &mut stack);
            found_regions.push((r.seed, area, mark.view().words().to_vec()));
        }
        found.count
    });
    let mut regions = Vec::with_capacity(found_regions.len());
    for (seed, area, words) in found_regions {
        let coverable =
            BitPlane::new(w, h, &words).map_or(0, |region| planes.count_coverable(&region));
        regions.push(Region {
            seed_px: seed,
            start_px: (f64::from(seed.0) + 0.5, f64::from(seed.1) + 0.5),
            cspace_px: area,
            coverable_px: coverable,
        });
    }
    regions.sort_by(|a, b| b.coverable_px.cmp(&a.coverable_px).then(b.cspace_px.cmp(&a.cspace_px)));
    Survey { regions, count: count.unwrap_or(0), coverable_px }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three rooms, 30 x 20, 20 x 20 and 10 x 10 free pixels, walls 2 px thick.
    fn three_rooms() -> Map {
        Map::from_fn(72, 24, |x, y| {
            let room =
                |x0: usize, x1: usize, y1: usize| (x0..x1).contains(&x) && (2..y1).contains(&y);
            room(2, 32, 22) || room(34, 54, 22) || room(56, 66, 12)
        })
    }

    #[test]
    fn rooms_are_found_largest_first() {
        let m = three_rooms();
        let s = survey(&m, 4.0, 0.0);
        assert_eq!(s.count, 3);
        let c: Vec<u64> = s.regions.iter().map(|r| r.coverable_px).collect();
        // A 4 px disc (radius 2) reaches every free pixel of a rectangular room but three in
        // each corner: the c-space's corner pixel centre is 2 px in from both walls, and the
        // corner pixels' centres (0.5, 0.5), (1.5, 0.5), (0.5, 1.5) from the corner are more
        // than 2 from it (2.83, 2.12, 2.12).
        assert_eq!(c, [600 - 12, 400 - 12, 100 - 12]);
        assert_eq!(s.coverable_px, 1100 - 36);
        assert!((s.share_pct(0) - 588.0 * 100.0 / 1064.0).abs() < 1e-9);
        // The seeds are c-space pixels: top-most, left-most of each room.
        assert_eq!(s.regions[0].seed_px, (4, 4));
        assert_eq!(s.regions[2].start_px, (58.5, 4.5));
        assert_eq!(s.region_of(&m, 4.0, 0.0, (40.0, 10.0)), Some(1));
        assert_eq!(s.region_of(&m, 4.0, 0.0, (33.0, 10.0)), None);
    }

    #[test]
    fn the_start_region_matches_the_planner() {
        let m = three_rooms();
        let s = survey(&m, 4.0, 0.0);
        for (i, r) in s.regions.iter().enumerate() {
            let params = isoc_core::plan::PlanParams {
                robot_width_px: 4.0,
                start: Some(isoc_core::Point::new(r.start_px.0 as f32, r.start_px.1 as f32)),
                ..Default::default()
            };
            let p = crate::planner::plan_map(&m, &params).unwrap();
            assert_eq!(u64::from(p.summary.stats.coverable_px), r.coverable_px, "region {i}");
        }
    }

    /// A corner of a 36 x 36 room closed off by single obstacle pixels on the line
    /// x + y = 14, three apart: their corners stand 2.83 px apart, less than a 3 px robot, and
    /// the c-space pixels on either side of each gap touch only at a corner (the judge's
    /// 8-connected c-space joins them). The survey and the planner both take the corner as a
    /// region of its own: the plan from the room places nothing there, so it leaves nothing
    /// out that it set out to cover, and covers its goal.
    fn room_with_a_pinched_corner() -> Map {
        Map::from_fn(36, 36, |x, y| !(x + y == 14 && x % 3 == 0))
    }

    #[test]
    fn a_corner_behind_a_pinch_is_a_region_of_its_own() {
        let m = room_with_a_pinched_corner();
        let s = survey(&m, 3.0, 0.0);
        assert_eq!(s.count, 2, "{s:?}");
        let corner = &s.regions[1];
        assert!(corner.seed_px.0 + corner.seed_px.1 < 14, "{corner:?}");
        for (i, r) in s.regions.iter().enumerate() {
            let params = isoc_core::plan::PlanParams {
                robot_width_px: 3.0,
                start: Some(isoc_core::Point::new(r.start_px.0 as f32, r.start_px.1 as f32)),
                ..Default::default()
            };
            let p = crate::planner::plan_map(&m, &params).unwrap();
            let stats = &p.summary.stats;
            assert_eq!(u64::from(stats.coverable_px), r.coverable_px, "region {i}");
            assert_eq!(stats.skipped, 0, "region {i}");
            assert!(stats.coverage_pct >= params.coverage_goal_pct, "region {i}: {stats:?}");
        }
    }
}
