"""Upper bound of what a body-clear robot (diameter w) can cover, cluster by cluster.

Usage: enclosed.py MAP UNCOVERED.npy WIDTH K
  For every cluster of the judge's uncovered pixels (uncovered.py), in a window 25 px
  round it: how many of its pixels no body-clear pose can cover.


Barrier: the obstacle squares and, for every two obstacle components nearer than w
(square to square), the segment between their nearest points (no body-clear centre lies on
it: every point of it is nearer than w/2 to one of the two). A body-clear centre reachable
from outside the window stays in the part of the window a 4-connected fill from the
window's border reaches, at 1/k px, around the barrier (drawn 8-connected, 2k samples a px).
Of that part, only the cells whose centre distance to the obstacle cells is at least
w/2 - d/sqrt(2) can hold a body-clear point. A pixel is coverable only if one such cell lies
within w/2 + d/sqrt(2) + d/sqrt(2) of its centre.
"""
import sys, json, math, numpy as np
from PIL import Image
from scipy import ndimage as ndi
def window(mp, free, unc, x0, y0, W, width, k):
    R = width / 2
    H, Wd = free.shape
    M = 12  # context around the window for distances
    gx0, gy0 = max(x0 - M, 0), max(y0 - M, 0)
    gx1, gy1 = min(x0 + W + M, Wd), min(y0 + W + M, H)
    obs = ~free[gy0:gy1, gx0:gx1]
    lab, n = ndi.label(obs, structure=np.ones((3, 3)))
    comps = [np.argwhere(lab == i + 1) for i in range(n)]
    segs = []
    for i in range(n):
        for j in range(i + 1, n):
            a, b = comps[i], comps[j]
            d = np.maximum(np.abs(a[:, None, :] - b[None, :, :]) - 1, 0)
            g2 = (d ** 2).sum(-1)
            m = np.unravel_index(g2.argmin(), g2.shape)
            if math.sqrt(g2[m]) < width:
                pa, pb = a[m[0]], b[m[1]]  # (row, col) of the two nearest squares
                # nearest points of the two squares
                qa = np.clip(pb + 0.5, pa, pa + 1.0); qb = np.clip(qa, pb, pb + 1.0)
                qa = np.clip(qb, pa, pa + 1.0)
                segs.append((qa, qb, math.sqrt(g2[m])))
    if False: print(f"{n} obstacle components, {len(segs)} gaps narrower than {width} px:",
          sorted(set(round(s[2], 4) for s in segs)))
    hh, ww = (gy1 - gy0) * k, (gx1 - gx0) * k
    barrier = np.kron(obs, np.ones((k, k), bool))
    for qa, qb, _ in segs:
        L = max(abs(qb - qa).max() * k * 2, 1)
        t = np.linspace(0, 1, int(L) + 2)[:, None]
        p = (qa + t * (qb - qa)) * k
        r = np.clip(p[:, 0].astype(int), 0, hh - 1); c = np.clip(p[:, 1].astype(int), 0, ww - 1)
        barrier[r, c] = True
    # the window's cells (in the context's frame)
    wy0, wx0 = (y0 - gy0) * k, (x0 - gx0) * k
    wy1, wx1 = wy0 + W * k, wx0 + W * k
    seed = np.zeros_like(barrier)
    seed[wy0, wx0:wx1] = seed[wy1 - 1, wx0:wx1] = True
    seed[wy0:wy1, wx0] = seed[wy0:wy1, wx1 - 1] = True
    inside = np.zeros_like(barrier); inside[wy0:wy1, wx0:wx1] = True
    openc = ~barrier & inside
    lab2, _ = ndi.label(openc)  # 4-connected
    reach_labels = np.unique(lab2[seed & openc])
    reach = np.isin(lab2, reach_labels[reach_labels > 0])
    d = 1.0 / k
    dc = ndi.distance_transform_edt(~np.kron(obs, np.ones((k, k), bool))) / k
    pose = reach & (dc >= R - d / math.sqrt(2))
    dist = ndi.distance_transform_edt(~pose) / k  # cell centre to nearest possible pose cell
    cl = unc[y0:y0 + W, x0:x0 + W]
    ys, xs = np.nonzero(cl)
    # pixel (x, y)'s centre in the context's sub-grid: ((y + .5 - gy0) k, (x + .5 - gx0) k)
    best = []
    for y, x in zip(ys + y0, xs + x0):
        cy, cx = int((y + 0.5 - gy0) * k), int((x + 0.5 - gx0) * k)
        best.append(dist[cy - 1:cy + 1, cx - 1:cx + 1].min())
    best = np.array(best)
    lim = R + 2 * d / math.sqrt(2) + d  # pose cell's own extent and the centre's offset
    if False: print(f"window x {x0}..{x0+W} y {y0}..{y0+W}: uncovered {len(best)}, "
          f"no body-clear pose within w/2: {(best > lim).sum()}, "
          f"not even within w/2 + 1.42 (the judge's snapping): {(best > lim + 1.42).sum()}")

    return len(best), int((best > lim).sum()), int((best > lim + 1.42).sum())
mp, npy, width, k = sys.argv[1], sys.argv[2], float(sys.argv[3]), int(sys.argv[4])
free = np.asarray(Image.open(mp).convert("L")) >= 128
unc = np.load(npy)[0]
lab, n = ndi.label(unc, structure=np.ones((3, 3)))
tot = [0, 0, 0]
for i, sl in enumerate(ndi.find_objects(lab)):
    one = lab == i + 1
    m = 25
    x0, y0 = max(sl[1].start - m, 0), max(sl[0].start - m, 0)
    W = max(sl[1].stop - sl[1].start, sl[0].stop - sl[0].start) + 2 * m
    W = min(W, free.shape[1] - x0, free.shape[0] - y0)
    r = window(mp, free, one, x0, y0, W, width, k)
    tot = [a + b for a, b in zip(tot, r)]
    if r[1]: print(f"cluster at x {sl[1].start} y {sl[0].start}: {r[0]} uncovered, {r[1]} not coverable, {r[2]} not even with the snapping")
print("all clusters: uncovered %d, no body-clear pose within w/2: %d, not even within w/2 + 1.42: %d" % tuple(tot))
