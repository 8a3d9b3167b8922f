#!/usr/bin/env python3
"""The peer's driver: plans a map with coverage-path-planner 1.4 (the CaSSAndRA core).

usage: run_peer.py MAP --width W -o PLAN.json [--simplify PX] [--loose] [--angles 0:180:5]
                   [--time-limit S] [--start X,Y] [--force]

The peer plans on a polygon, not on a grid, so the map is turned into one:

1. The free space is the exact union of the free pixels' squares (pixel (c, r) spans
   [c, c+1) x [r, r+1), x right, y down; a pixel >= 128 is free; outside the image is
   obstacle). It is eroded by w/2 + 0.05 px (round joins, 16 segments a quarter circle: the
   chords cut the arcs by at most 0.01 px) and the largest c-space component is kept, as isoc
   does.
2. The body-clear variant (default, `--simplify 0.1`) erodes that c-space by the simplification
   tolerance more and then simplifies its outline by the same tolerance (Douglas-Peucker moves
   no vertex farther than that), so that the outline stays inside the exact c-space. The loose
   variant (`--simplify 1 --loose`) simplifies in place, as a contour of a pixel c-space would
   be, and accepts plans within 1 px of the walls (the judge's collision tolerance).
3. The polygon (outline and holes) goes to the peer, from the start (default: the outline's
   vertex nearest the image's top-left corner), with pattern = lines, offset = w,
   distanceToBorder = w/2, one border lap and one lap around each hole, at every angle of
   `--angles` (default 0, 5, ..., 175 degrees).
4. Of those plans it keeps the shortest that is body-clear (the exact distance of every segment
   to the free polygon's outline is at least w/2 - 1e-3 px, or w/2 - 1 px with `--loose`) and
   covers at least 99.5 % (recomputed here by the judge's published definition: the free pixels
   within w/2 of the start's c-space component, a pixel covered when its centre is within w/2
   of the path), else the best-covering body-clear one, else the best-covering one.

The planning time reported (`stats.plan_ms`) is the sum of the `computeFullTask` calls. The peer
prints every decision on stdout; that goes to /dev/null while it plans. With `--time-limit`, the
angles run in a child process that is stopped when the limit passes; the best plan of the
angles done by then is kept (and `stats.angles_done` says how many).

Exit status: 0 with a plan written; 2 on bad input (the message on stderr); 3 when no angle gave
a plan within the time limit. An existing output file is never overwritten unless `--force`.
"""
import argparse
import json
import math
import multiprocessing as mp
import os
import sys
import time

import numpy as np
import shapely
from PIL import Image
from scipy import ndimage as ndi
from shapely.geometry import LineString, MultiPolygon, Polygon, box
from shapely.ops import unary_union

import coverage_path_planner as cpp

# Erosion beyond w/2: the chords of the round joins cut the arcs by at most 0.01 px.
EROSION_SLACK_PX = 0.05
# Segments a quarter circle in the round joins.
QUAD_SEGS = 16
# A plan is body-clear when no segment comes closer to the walls than w/2 - this.
CLEAR_TOLERANCE_PX = 1e-3
# The loose variant accepts what the judge's collision count forgives.
LOOSE_TOLERANCE_PX = 1.0
# The coverage a plan must reach to be chosen for its length, percent.
COVERAGE_GOAL_PCT = 99.5
# Path sampling step when marking covered pixels, px.
SAMPLE_STEP_PX = 0.5
# The judge's allowance for snapping a sample to its pixel (half a diagonal), px.
SNAP_PX = 0.71


class DriverError(Exception):
    """Bad input: reported on stderr, exit status 2."""


def load_free(path):
    """The free pixels of a greyscale map (>= 128 free)."""
    try:
        img = Image.open(path)
        img.load()
    except (OSError, ValueError) as e:
        raise DriverError(f"cannot read map '{path}': {e}") from e
    free = np.asarray(img.convert("L")) >= 128
    if not free.any():
        raise DriverError(f"map '{path}' has no free pixel")
    return free


def free_polygon(free):
    """The exact union of the free pixels' squares, from the maximal rectangles of equal runs."""
    h, w = free.shape
    rects = []
    open_runs = {}  # (c0, c1) -> first row
    for r in range(h + 1):
        runs = set()
        if r < h:
            row = np.concatenate(([False], free[r], [False]))
            d = np.flatnonzero(np.diff(row.astype(np.int8)))
            runs = {(int(d[i]), int(d[i + 1])) for i in range(0, len(d), 2)}
        for run in list(open_runs):
            if run not in runs:
                rects.append(box(run[0], open_runs.pop(run), run[1], r))
        for run in runs:
            open_runs.setdefault(run, r)
    return unary_union(rects)


def largest(geom):
    """The largest polygon of a (multi)polygon, or None when empty."""
    if geom.is_empty:
        return None
    if isinstance(geom, Polygon):
        return geom
    parts = [g for g in getattr(geom, "geoms", []) if isinstance(g, Polygon)]
    return max(parts, key=lambda g: g.area) if parts else None


def cspace_polygon(free_poly, width, simplify, loose):
    """The polygon handed to the peer: the robot centre's free space (see the module doc)."""
    r = width / 2.0 + EROSION_SLACK_PX
    c = largest(free_poly.buffer(-r, quad_segs=QUAD_SEGS, join_style="round"))
    if c is None:
        raise DriverError(f"no room for a {width} px robot on this map")
    if simplify > 0:
        if not loose:
            c = largest(c.buffer(-simplify, quad_segs=QUAD_SEGS, join_style="round"))
            if c is None:
                raise DriverError("the c-space vanishes when eroded by the simplification")
        c = c.simplify(simplify, preserve_topology=True)
        c = largest(c if c.is_valid else shapely.make_valid(c))
        if c is None:
            raise DriverError("the c-space vanishes when simplified")
    return shapely.geometry.polygon.orient(c)


def top_left_vertex(cspace):
    """The default start: the outline's vertex nearest the image's top-left corner (least x + y,
    then least y). The start moves the peer's greedy linking: on 01_001 at 0 degrees, this start
    gives 10513 px and the outline's first vertex (bottom left) 11090 px."""
    pts = list(cspace.exterior.coords)[:-1]
    return min(pts, key=lambda p: (p[0] + p[1], p[1]))


def to_cpp(ring):
    pts = list(ring.coords)[:-1]
    return cpp.Polygon([cpp.Point(float(x), float(y)) for x, y in pts])


def plan_angle(cspace, width, start, angle_deg):
    """One computeFullTask call: (waypoints, seconds)."""
    env = cpp.Environment(to_cpp(cspace.exterior))
    for hole in cspace.interiors:
        env.addObstacle(to_cpp(hole))
    s = cpp.PathSettings()
    s.pattern = "lines"
    s.offset = float(width)
    s.distanceToBorder = width / 2.0
    s.angle = math.radians(angle_deg)
    s.mowArea = True
    s.mowBorder = True
    s.borderLaps = 1
    s.mowExclusionsBorder = True
    s.exclusionsBorderLaps = 1
    svc = cpp.PathService()
    t0 = time.perf_counter()
    res = svc.computeFullTask(env, s, cpp.Point(float(start[0]), float(start[1])))
    dt = time.perf_counter() - t0
    return [(p.x, p.y) for p in res.path.getPoints()], dt


def quiet_worker(conn, cspace_wkb, width, start, angles):
    """Plans every angle with stdout on /dev/null and sends (angle, points, seconds) back."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    cspace = shapely.from_wkb(cspace_wkb)
    for a in angles:
        try:
            pts, dt = plan_angle(cspace, width, start, a)
            conn.send((a, pts, dt, None))
        except Exception as e:  # the peer's own failure on one angle
            conn.send((a, None, 0.0, str(e)))
    conn.send(None)
    conn.close()


def run_angles(cspace, width, start, angles, time_limit):
    """Yields (angle, points, seconds, error) for the angles done within the time limit."""
    ctx = mp.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    p = ctx.Process(target=quiet_worker, args=(child, cspace.wkb, width, start, angles))
    p.start()
    child.close()
    deadline = time.monotonic() + time_limit if time_limit else None
    try:
        while True:
            wait = None if deadline is None else max(0.0, deadline - time.monotonic())
            if not parent.poll(wait):
                print(f"time limit of {time_limit} s reached", file=sys.stderr)
                break
            try:
                msg = parent.recv()
            except EOFError:
                break
            if msg is None:
                break
            yield msg
    finally:
        if p.is_alive():
            p.terminate()
        p.join()


class Judge:
    """Coverage and clearance of a plan by the judge's published definitions (our own code)."""

    def __init__(self, free, free_poly, width):
        self.free = free
        self.h, self.w = free.shape
        self.r = width / 2.0
        clear = ndi.distance_transform_edt(np.pad(free, 1, constant_values=False))[1:-1, 1:-1]
        self.cspace = clear >= self.r + 0.5
        self.labels, _ = ndi.label(self.cspace, structure=np.ones((3, 3)))
        self.coverable = {}
        self.free_poly = free_poly
        self.walls = free_poly.boundary
        shapely.prepare(self.free_poly)
        shapely.prepare(self.walls)

    def coverable_of(self, start):
        c, r = int(math.floor(start[0])), int(math.floor(start[1]))
        lab = self.labels[r, c] if 0 <= r < self.h and 0 <= c < self.w else 0
        if lab == 0:
            _, idx = ndi.distance_transform_edt(self.labels == 0, return_indices=True)
            rr = min(max(r, 0), self.h - 1)
            cc = min(max(c, 0), self.w - 1)
            lab = self.labels[idx[0][rr, cc], idx[1][rr, cc]]
        if lab not in self.coverable:
            near = ndi.distance_transform_edt(self.labels != lab) <= self.r
            self.coverable[lab] = near & self.free
        return self.coverable[lab]

    def coverage_pct(self, pts):
        pts = np.asarray(pts, dtype=float)
        out = [pts[:1]]
        for a, b in zip(pts[:-1], pts[1:]):
            n = max(1, int(math.ceil(float(np.hypot(*(b - a))) / SAMPLE_STEP_PX)))
            out.append(a + (np.arange(1, n + 1)[:, None] / n) * (b - a))
        s = np.concatenate(out)
        cols, rows = np.floor(s[:, 0]).astype(int), np.floor(s[:, 1]).astype(int)
        inside = (cols >= 0) & (cols < self.w) & (rows >= 0) & (rows < self.h)
        trace = np.zeros_like(self.free)
        trace[rows[inside], cols[inside]] = True
        covered = (ndi.distance_transform_edt(~trace) <= self.r + SNAP_PX) & self.free
        cov = self.coverable_of(pts[0])
        return 100.0 * float((covered & cov).sum()) / max(1, int(cov.sum()))

    def clearance(self, pts):
        """The exact least distance of the path's segments to the walls (negative: crosses one)."""
        if len(pts) < 2:
            return -math.inf
        segs = shapely.linestrings(np.stack([np.asarray(pts[:-1]), np.asarray(pts[1:])], axis=1))
        d = float(shapely.distance(segs, self.walls).min())
        inside = shapely.contains_xy(self.free_poly, pts[0][0], pts[0][1])
        return d if inside else -d


def length(pts):
    a = np.asarray(pts, dtype=float)
    return float(np.hypot(*np.diff(a, axis=0).T).sum()) if len(a) > 1 else 0.0


def parse_angles(text):
    try:
        if ":" in text:
            lo, hi, step = (float(v) for v in text.split(":"))
            if step <= 0 or hi <= lo:
                raise ValueError
            return [lo + i * step for i in range(int(math.ceil((hi - lo) / step - 1e-9)))]
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is neither LO:HI:STEP nor a list of degrees")


def parse_point(text):
    try:
        x, y = (float(v) for v in text.split(","))
        return (x, y)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not X,Y")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("map")
    ap.add_argument("--width", type=float, required=True, help="robot width, px")
    ap.add_argument("-o", "--out", required=True, help="plan JSON to write")
    ap.add_argument("--simplify", type=float, default=0.1, help="outline simplification, px")
    ap.add_argument("--loose", action="store_true", help="simplify in place, accept 1 px contact")
    ap.add_argument("--angles", type=parse_angles, default=parse_angles("0:180:5"))
    ap.add_argument("--time-limit", type=float, default=0.0, help="seconds for all angles (0: none)")
    ap.add_argument("--start", type=parse_point, help="start X,Y px (default: the outline's vertex nearest the top-left corner)")
    ap.add_argument("--force", action="store_true", help="overwrite an existing output")
    a = ap.parse_args(argv)
    try:
        if not a.width > 0 or not math.isfinite(a.width):
            raise DriverError(f"--width must be positive, not {a.width}")
        if a.simplify < 0 or not math.isfinite(a.simplify):
            raise DriverError(f"--simplify must be >= 0, not {a.simplify}")
        if os.path.exists(a.out) and not a.force:
            raise DriverError(f"'{a.out}' exists (give --force to overwrite it)")
        free = load_free(a.map)
        free_poly = free_polygon(free)
        cspace = cspace_polygon(free_poly, a.width, a.simplify, a.loose)
        start = a.start or top_left_vertex(cspace)
        if not cspace.covers(shapely.Point(start)):
            raise DriverError(f"start {start} is not in the c-space")
    except DriverError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2

    judge = Judge(free, free_poly, a.width)
    need = a.width / 2.0 - (LOOSE_TOLERANCE_PX if a.loose else CLEAR_TOLERANCE_PX)
    tried = []
    for angle, pts, dt, err in run_angles(cspace, a.width, start, a.angles, a.time_limit):
        if err is not None or not pts or len(pts) < 2:
            print(f"angle {angle:g}: the peer failed ({err or 'no path'})", file=sys.stderr)
            tried.append({"angle_deg": angle, "ms": dt * 1e3, "failed": True})
            continue
        t = {
            "angle_deg": angle,
            "ms": dt * 1e3,
            "pts": pts,
            "length_px": length(pts),
            "coverage_pct": judge.coverage_pct(pts),
            "clearance_px": judge.clearance(pts),
        }
        t["clear"] = t["clearance_px"] >= need
        tried.append(t)
        print(
            f"angle {angle:5.1f}: {t['length_px']:9.1f} px, {t['coverage_pct']:6.2f} %, "
            f"clearance {t['clearance_px']:.3f} px, {t['ms']:.0f} ms",
            file=sys.stderr,
        )
    ok = [t for t in tried if "pts" in t]
    if not ok:
        print("error: no angle gave a plan", file=sys.stderr)
        return 3
    fit = "within 1 px of body-clear" if a.loose else "body-clear"
    good = [t for t in ok if t["clear"] and t["coverage_pct"] >= COVERAGE_GOAL_PCT]
    if good:
        best, why = min(good, key=lambda t: t["length_px"]), f"shortest {fit} reaching the goal"
    elif any(t["clear"] for t in ok):
        best = max((t for t in ok if t["clear"]), key=lambda t: t["coverage_pct"])
        why = f"best-covering {fit} (none reached the goal)"
    else:
        best, why = max(ok, key=lambda t: t["coverage_pct"]), f"best-covering (none {fit})"
    doc = {
        "planner": "coverage-path-planner " + cpp.PathService().getVersion(),
        "map": os.path.basename(a.map),
        "width_px": a.width,
        "settings": {
            "pattern": "lines",
            "offset_px": a.width,
            "distance_to_border_px": a.width / 2.0,
            "border_laps": 1,
            "exclusion_laps": 1,
            "erosion_px": a.width / 2.0 + EROSION_SLACK_PX,
            "simplify_px": a.simplify,
            "loose": a.loose,
            "start_px": list(start),
            "cspace_vertices": len(cspace.exterior.coords) + sum(len(i.coords) for i in cspace.interiors),
            "cspace_holes": len(cspace.interiors),
        },
        "chosen": why,
        "angle_deg": best["angle_deg"],
        "waypoints_px": [[round(x, 4), round(y, 4)] for x, y in best["pts"]],
        "stats": {
            "plan_ms": sum(t["ms"] for t in tried),
            "angles_done": len(tried),
            "angles_asked": len(a.angles),
            "length_px": best["length_px"],
            "coverage_pct": best["coverage_pct"],
            "clearance_px": best["clearance_px"],
        },
        "angles": [{k: v for k, v in t.items() if k != "pts"} for t in tried],
    }
    tmp = a.out + ".part"
    with open(tmp, "w") as f:
        json.dump(doc, f)
    os.replace(tmp, a.out)
    print(
        f"{a.map}: angle {best['angle_deg']:g} ({why}), {best['length_px']:.1f} px, "
        f"{best['coverage_pct']:.2f} %, clearance {best['clearance_px']:.3f} px, "
        f"{doc['stats']['plan_ms']:.0f} ms in {len(tried)} angles",
        file=sys.stderr,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
