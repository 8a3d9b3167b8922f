#!/usr/bin/env python3
"""Which of the judge's uncovered pixels can a body-clear robot cover at all? (a first cut)

Usage: uncovered.py MAP PLAN.json WIDTH [K] [OUT.npy]
  Replays evaluate.py's coverable and covered sets, prints its uncovered count, and bounds
  which of those a body-clear pose could cover at 1/K px (default 4); OUT.npy keeps the
  uncovered mask for enclosed.py.

Exact clearance: distance from the robot centre to every obstacle square >= w/2.
On a sub-grid of step d = 1/k px, d_c = distance between sub-cell centres (EDT of the
k-times upsampled obstacle image) bounds the exact distance: d_c - sqrt(2)/(2k) <= d_e <= d_c.
Upper bound of the reachable body-clear set S: every point of S lies within d/sqrt(2) of a
grid point g with d_c(g) >= w/2 - d/sqrt(2), in the 8-connected component U of the start.
Lower bound: grid points with d_c - sqrt(2)/(2k) >= w/2 + d/sqrt(2) (every step between two
8-neighbours of them is exactly clear), component L of the start.
"""
import json, math, sys
import numpy as np
from PIL import Image
from scipy import ndimage as ndi

mp, plan, width = sys.argv[1], sys.argv[2], float(sys.argv[3])
k = int(sys.argv[4]) if len(sys.argv) > 4 else 4
img = np.asarray(Image.open(mp).convert("L"))
free = img >= 128
h, w = free.shape
R = width / 2
pts = np.asarray(json.load(open(plan))["waypoints_px"], float)

# --- the judge's sets (as evaluate.py computes them)
padded = np.pad(free, 1, constant_values=False)
clear = ndi.distance_transform_edt(padded)[1:-1, 1:-1]
cspace = clear >= R + 0.5
lab, _ = ndi.label(cspace, structure=np.ones((3, 3)))
r0, c0 = int(pts[0, 1]), int(pts[0, 0])
comp = lab == lab[r0, c0]
coverable = (ndi.distance_transform_edt(~comp) <= R) & free
def sample(p, step=0.5):
    out = [p[:1]]
    for a, b in zip(p[:-1], p[1:]):
        n = max(1, int(math.ceil(float(np.hypot(*(b - a))) / step)))
        t = np.arange(1, n + 1)[:, None] / n
        out.append(a + t * (b - a))
    return np.concatenate(out)
s = sample(pts)
cols, rows = np.floor(s[:, 0]).astype(int), np.floor(s[:, 1]).astype(int)
trace = np.zeros((h, w), bool); trace[rows, cols] = True
covered = (ndi.distance_transform_edt(~trace) <= R + 0.71) & free
unc = coverable & ~covered
print(f"judge: coverable {coverable.sum()} covered {(covered & coverable).sum()} "
      f"uncovered {unc.sum()} coverage {100 * (covered & coverable).sum() / coverable.sum():.3f} %")

# --- the exact clearance on the sub-grid
d = 1.0 / k
obs = np.kron(~padded, np.ones((k, k), bool))   # padded: outside the image is obstacle
dc = ndi.distance_transform_edt(~obs) / k            # sub-centre to nearest obstacle sub-centre
dc = dc[k:-k, k:-k]                                   # back to the image, (h*k, w*k)
half = math.sqrt(2) / (2 * k)
st = (int(pts[0, 1] * k), int(pts[0, 0] * k))
def component(mask):
    l, _ = ndi.label(mask, structure=np.ones((3, 3)))
    v = l[st]
    if v == 0:  # the start is on the set's edge: the component nearest to it
        idx = ndi.distance_transform_edt(l == 0, return_distances=False, return_indices=True)
        v = l[idx[0][st], idx[1][st]]
    return l == v
U = component(dc >= R - d / math.sqrt(2))
L = component(dc - half >= R + d / math.sqrt(2))
# distance (px) from every pixel centre to the nearest point of U / L
def dist_to(mask):
    dd = ndi.distance_transform_edt(~mask) / k
    # pixel centre (c+0.5, r+0.5) sits between sub-cells: take the 2x2 sub-cells round it
    a = k // 2
    sub = [dd[a - 1 + i::k, a - 1 + j::k][:h, :w] for i in (0, 1) for j in (0, 1)]
    return np.minimum.reduce(sub)
dU = dist_to(U)
dL = dist_to(L)
off = math.sqrt(2) * d / 2   # a pixel centre is this far from the sub-cell centres round it
phys_upper = dU <= R + d / math.sqrt(2) + off          # some body-clear pose within R, at best
phys_lower = dL <= R - off                              # surely within R of a body-clear pose
judge_upper = dU <= R + 0.71 + 0.71 + d / math.sqrt(2) + off
print(f"k={k}: uncovered by the judge: {unc.sum()}")
print(f"  no body-clear pose within w/2 (not coverable, physically): {(unc & ~phys_upper).sum()}")
print(f"  not even with the judge's snapping margins: {(unc & ~judge_upper).sum()}")
print(f"  surely coverable from a body-clear reachable pose: {(unc & phys_lower).sum()}")
print(f"  undecided: {(unc & phys_upper & ~phys_lower).sum()}")
cov_phys = coverable & phys_upper
print(f"coverable and physically coverable (upper bound): {cov_phys.sum()} of {coverable.sum()}; "
      f"coverage of it {100 * (covered & cov_phys).sum() / cov_phys.sum():.3f} %")
if len(sys.argv) > 5:
    np.save(sys.argv[5], np.stack([unc, phys_upper, phys_lower, judge_upper]))
