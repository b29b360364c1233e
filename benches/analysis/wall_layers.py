#!/usr/bin/env python3
"""Still water's pressure by distance from the nearest side wall, against rho0 g (H - y).

For each frame given, the fluid particles with LO <= y < HI are binned by their distance from
the nearest side wall of the tank [0, LX] x [0, LZ] (bins one spacing wide: the first bin holds
the first layer of particles along the walls). The script prints, per bin, the mean over the
frames of the bin's mean of p - rho0 g (H - y), in % of rho0 g H.

Reads frames of `springsph run` (VTU, binary, base64 with a 64-bit header, as springsph
writes them). Usage (needs numpy):
  python3 benches/analysis/wall_layers.py FRAME.vtu [FRAME.vtu ...] --spacing D --depth H
      --width LX LZ [--band LO HI] [--layers N]
"""
import argparse
import base64
import re
import struct

import numpy as np

TYPES = {"Float32": np.float32, "UInt8": np.uint8, "UInt32": np.uint32, "UInt64": np.uint64}


def read_arrays(path):
    """The frame's arrays by name; the unnamed three-component Float32 array is 'points'."""
    text = open(path).read()
    pattern = (
        r'<DataArray type="(\w+)"(?: Name="(\w+)")? format="binary" '
        r'NumberOfComponents="(\d+)">([^<]*)</DataArray>'
    )
    arrays = {}
    for kind, name, components, data in re.findall(pattern, text):
        raw = base64.b64decode(data.strip())
        size = struct.unpack("<Q", raw[:8])[0]
        values = np.frombuffer(raw[8 : 8 + size], dtype=TYPES[kind])
        if int(components) > 1:
            values = values.reshape(-1, int(components))
        arrays[name or "points"] = values
    return arrays


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("frames", nargs="+")
    parser.add_argument("--spacing", type=float, required=True)
    parser.add_argument("--depth", type=float, required=True, help="the water's depth H (m)")
    parser.add_argument("--width", type=float, nargs=2, required=True, metavar=("LX", "LZ"))
    parser.add_argument("--band", type=float, nargs=2, default=(0.04, 0.08), metavar=("LO", "HI"))
    parser.add_argument("--layers", type=int, default=5)
    parser.add_argument("--rho0", type=float, default=1000.0)
    parser.add_argument("--g", type=float, default=9.81)
    args = parser.parse_args()
    (lx, lz), d = args.width, args.spacing
    scale = args.rho0 * args.g * args.depth
    totals = np.zeros(args.layers)
    for path in args.frames:
        arrays = read_arrays(path)
        x, p = arrays["points"].astype(np.float64), arrays["pressure"].astype(np.float64)
        fluid = arrays["kind"] == 0 if "kind" in arrays else np.ones(len(p), bool)
        y = x[:, 1]
        off = p - args.rho0 * args.g * (args.depth - y)
        wall = np.minimum.reduce([x[:, 0], lx - x[:, 0], x[:, 2], lz - x[:, 2]])
        band = fluid & (y >= args.band[0]) & (y < args.band[1])
        for k in range(args.layers):
            chosen = band & (wall >= k * d) & (wall < (k + 1) * d)
            totals[k] += off[chosen].mean() / scale * 100.0
    means = totals / len(args.frames)
    print(f"{len(args.frames)} frames, {args.band[0]} <= y < {args.band[1]} m")
    for k, mean in enumerate(means):
        print(f"layer {k + 1}: {mean:+.2f} % of rho0 g H")


if __name__ == "__main__":
    main()
