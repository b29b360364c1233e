#!/usr/bin/env python3
"""The spiky gradient's moments on a frame's particles, against the rest lattice's.

For each interior particle i (more than 2.5 h from the side walls, the floor and the highest
particle): M0 = sum_j m_j W_poly6(r_ij) / rho0 (the density sum over rho0) and
M1 = sum_j (m_j / rho0) (y_j - y_i) dW_spiky/dy_i (the discrete gradient of a linear field in
y). The masses are springsph's lattice calibration, m = rho0 d^3 / sum_lattice W_poly6 (as in
lattice_moments.py). It prints the means of M0 and M1 and M0/M1, the ratio the interior's
pressure gradient would take to balance gravity if the term 2 p_i sum_j (m_j/rho^2) grad W_ij
vanished, as it does on a lattice.

Reads a frame of `springsph run` (VTU, binary, base64 with a 64-bit header, as springsph
writes it). Usage (needs numpy):
  python3 benches/analysis/settled_moments.py FRAME.vtu --spacing D --support H --width LX LZ
"""
import argparse
import base64
import math
import re
import struct

import numpy as np


def read_points(path):
    """The frame's point coordinates (the unnamed three-component Float32 array)."""
    text = open(path).read()
    pattern = r'<DataArray type="Float32" format="binary" NumberOfComponents="3">([^<]*)</DataArray>'
    raw = base64.b64decode(re.search(pattern, text).group(1).strip())
    size = struct.unpack("<Q", raw[:8])[0]
    return np.frombuffer(raw[8 : 8 + size], dtype=np.float32).reshape(-1, 3).astype(np.float64)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("frame")
    parser.add_argument("--spacing", type=float, required=True)
    parser.add_argument("--support", type=float, required=True)
    parser.add_argument("--width", type=float, nargs=2, required=True, metavar=("LX", "LZ"))
    args = parser.parse_args()
    d, h = args.spacing, args.support
    poly6 = lambda r: 315 / (64 * math.pi * h**9) * np.clip(h * h - r * r, 0, None) ** 3
    reach = int(math.ceil(h / d))
    lattice = [
        poly6(np.array(d * math.sqrt(x * x + y * y + z * z)))
        for x in range(-reach, reach + 1)
        for y in range(-reach, reach + 1)
        for z in range(-reach, reach + 1)
    ]
    volume = 1.0 / float(np.sum(lattice))  # m_j / rho0 = 1 / sum_lattice W_poly6
    points = read_points(args.frame)
    margin, top = 2.5 * h, points[:, 1].max()
    (lx, lz) = args.width
    inner = np.where(
        (points[:, 0] > margin) & (points[:, 0] < lx - margin)
        & (points[:, 2] > margin) & (points[:, 2] < lz - margin)
        & (points[:, 1] > margin) & (points[:, 1] < top - margin)
    )[0]
    m0, m1 = [], []
    for i in inner:
        r = points - points[i]
        dist = np.linalg.norm(r, axis=1)
        near = (dist < h) & (dist > 0)
        m0.append(volume * (float(np.sum(poly6(dist[dist < h])))))
        # dW/dy_i = -W'(r) (y_j - y_i) / r with W'(r) = -45/(pi h^6) (h - r)^2.
        slope = 45 / (math.pi * h**6) * (h - dist[near]) ** 2
        m1.append(volume * float(np.sum(slope * r[near, 1] ** 2 / dist[near])))
    m0, m1 = np.mean(m0), np.mean(m1)
    print(f"{len(inner)} interior particles: M0 {m0:.4f}  M1 {m1:.4f}  M0/M1 {m0 / m1:.4f}")


if __name__ == "__main__":
    main()
