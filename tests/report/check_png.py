#!/usr/bin/python3
"""Checks that a browser's screenshot of a tcal report shows the report:
not blank, and the plots drawn (the data points' blue #1f77b4 spread over
several plots, the field-of-view box's green #2ca02c present).

Usage: check_png.py SHOT.png MIN_POINT_PIXELS
Exit 0 when it rendered, 1 with the reason otherwise."""
import sys

import numpy as np
from PIL import Image


def main():
    path, min_points = sys.argv[1], int(sys.argv[2])
    a = np.asarray(Image.open(path).convert("RGB"), dtype=np.int32)
    h, w, _ = a.shape

    def near(rgb, tol=12):
        return np.all(np.abs(a - np.array(rgb)) <= tol, axis=2)

    frac = float(np.mean(np.any(a != 255, axis=2)))
    colours = len(np.unique((a >> 3).reshape(-1, 3), axis=0))
    # Anti-aliased edges blend with white: the cores of the dots are exact.
    blue = near((31, 119, 180))
    green = int(near((44, 160, 44)).sum())
    ys, xs = np.nonzero(blue)
    span = (int(xs.max() - xs.min() + 1), int(ys.max() - ys.min() + 1)) if xs.size else (0, 0)
    print(f"{path}: {w}x{h}, non-white {frac:.3%}, {colours} colours, "
          f"point pixels {int(blue.sum())} spanning {span[0]}x{span[1]}, box pixels {green}")
    if frac < 0.01 or colours < 8:
        sys.exit("blank: the page did not render")
    if blue.sum() < min_points:
        sys.exit(f"only {int(blue.sum())} point pixels: the plots are not drawn")
    if span[0] < w // 3 or span[1] < h // 8:
        sys.exit("the points do not spread over several plots")
    if green < 50:
        sys.exit("no field-of-view box drawn")


if __name__ == "__main__":
    main()
