#!/usr/bin/env python3
"""Writes valley-200x100.asc, the synthetic valley of scenarios/valley-20000.ron: an ESRI ASCII
grid of 1 m cells, 200 m along the valley (x, east) by 100 m across (y, north), no dependencies.

Elevation (m) at (x, y), x in [-140, 60], y in [-50, 50], node centres on whole metres:

    z(x, y) = H (x / Lr)^2 [x < 0]  +  c(x) y^2
    c(x)    = c0                              for x <= 0
            = c0 (1 - 3 s^2 + 2 s^3), s = x / Lf   for 0 < x < Lf
            = 0                               for x >= Lf

with H = 70 m, Lr = 140 m, c0 = 0.008 1/m, Lf = 40 m: a thalweg descending along x from 70 m
at x = -140 m (gradient 1, 45 deg) to 0 at x = 0 (gradient 0) along a parabola, a parabolic
cross-section rising 20 m at |y| = 50 m (side gradient 0.8, 38.7 deg, at the rim), opening
smoothly (c'(0) = c'(Lf) = 0) into a run-out flat: the plane z = 0 for x >= 40 m. Every slope
is continuous, so two neighbouring cells fold by at most about 4.3 deg (the fade's curvature at
the rim), under talus's 10 deg smooth angle: the raster has no ridge or valley edge.

Usage: python3 make-valley.py  (writes valley-200x100.asc beside this script)
"""
import os

H, LR, C0, LF = 70.0, 140.0, 0.008, 40.0
X0, X1, Y0, Y1, CELL = -140, 60, -50, 50, 1


def c(x):
    if x <= 0.0:
        return C0
    if x >= LF:
        return 0.0
    s = x / LF
    return C0 * (1.0 - 3.0 * s * s + 2.0 * s * s * s)


def z(x, y):
    thalweg = H * (x / LR) ** 2 if x < 0.0 else 0.0
    return thalweg + c(x) * y * y


def main():
    ncols = (X1 - X0) // CELL + 1
    nrows = (Y1 - Y0) // CELL + 1
    lines = [
        f"ncols {ncols}",
        f"nrows {nrows}",
        f"xllcenter {X0}",
        f"yllcenter {Y0}",
        f"cellsize {CELL}",
        "NODATA_value -9999",
    ]
    # The first row is the northmost (largest y).
    for r in range(nrows):
        y = Y1 - r * CELL
        lines.append(" ".join(f"{z(X0 + k * CELL, y):.4f}" for k in range(ncols)))
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "valley-200x100.asc")
    with open(out, "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
