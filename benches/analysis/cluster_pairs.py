#!/usr/bin/env python3
"""How many pair terms a cluster-pair neighbour list would evaluate, against the pairs it needs.

GROMACS-style cluster lists group K particles that are close in a cell order into a cluster
and list, for each cluster, the clusters whose bounding boxes come within the support radius
(plus a Verlet skin). A pass then evaluates every particle of one cluster against every particle
of the other, masked by the distance, with no per-pair index and no per-step filter. It pays
only when most of the evaluated terms are real pairs. This script measures that share on
box-drop's water block at rest: an n x n x n lattice of spacing d, each coordinate jittered
uniformly by up to `jitter` spacings, support radius h.

For cells of side c (the particles sorted by cell, z slowest, then y, then x), clusters of K
consecutive particles, and a skin s, it prints the terms evaluated per particle and the
efficiency (real pairs / evaluated terms), for the K x K form (cluster against cluster) and
the 1 x K form (each particle against the clusters its sphere reaches; sampled on every
`sample`-th particle).

Usage (needs numpy):
  python3 benches/analysis/cluster_pairs.py [--n 30] [--spacing 0.05] [--support 0.1]
      [--jitter 0.1] [--seed 1] [--sample 7]
"""
import argparse
import itertools

import numpy as np


def lattice(n, spacing, jitter, seed):
    """The jittered n^3 lattice's positions, in lattice order (x slowest)."""
    rng = np.random.default_rng(seed)
    index = np.stack(np.meshgrid(*[np.arange(n)] * 3, indexing="ij"), -1).reshape(-1, 3)
    offsets = rng.uniform(-jitter * spacing, jitter * spacing, index.shape)
    return index * spacing + offsets


def real_pairs(x, n, spacing, jitter, h):
    """Ordered pairs (i, j), i != j, closer than h, counted by lattice offsets (exact: an
    offset whose shortest possible separation is at least h holds no pair)."""
    grid = x.reshape(n, n, n, 3)
    reach = int(np.ceil((h + 2 * jitter * spacing) / spacing))
    count = 0
    for o in itertools.product(range(-reach, reach + 1), repeat=3):
        if o == (0, 0, 0):
            continue
        a = grid[max(0, -o[0]):n - max(0, o[0]),
                 max(0, -o[1]):n - max(0, o[1]),
                 max(0, -o[2]):n - max(0, o[2])]
        b = grid[max(0, o[0]):n - max(0, -o[0]),
                 max(0, o[1]):n - max(0, -o[1]),
                 max(0, o[2]):n - max(0, -o[2])]
        count += int((((a - b) ** 2).sum(-1) < h * h).sum())
    return count


def clusters(x, cell, k):
    """Bounding boxes (lo, hi) of the clusters of k consecutive particles in cell order."""
    c = np.floor((x - x.min(0)) / cell).astype(np.int64)
    key = (c[:, 2] * 100_000 + c[:, 1]) * 100_000 + c[:, 0]
    ordered = x[np.argsort(key, kind="stable")]
    m = len(ordered) // k * k
    grouped = ordered[:m].reshape(-1, k, 3)
    return grouped.min(1), grouped.max(1), m


def box_gap2(lo_a, hi_a, lo, hi):
    """Squared gaps between one box (or point, lo_a == hi_a) and many boxes."""
    gap = np.maximum(0.0, np.maximum(lo - hi_a, lo_a - hi))
    return (gap * gap).sum(-1)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--n", type=int, default=30)
    parser.add_argument("--spacing", type=float, default=0.05)
    parser.add_argument("--support", type=float, default=0.1)
    parser.add_argument("--jitter", type=float, default=0.1)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--sample", type=int, default=7)
    args = parser.parse_args()
    d, h = args.spacing, args.support
    x = lattice(args.n, d, args.jitter, args.seed)
    pairs = real_pairs(x, args.n, d, args.jitter, h)
    per_particle = pairs / len(x)
    print(f"{len(x)} particles, {per_particle:.2f} real neighbours each (h = {h} m)")
    print("cell (m) | K | skin (m) | K x K terms/particle | efficiency | 1 x K terms/particle | efficiency")
    for cell in (d, 2 * d, 1.2 * h):
        for k in (4, 8, 16):
            lo, hi, m = clusters(x, cell, k)
            for skin in (0.0, 0.2 * h):
                reach2 = (h + skin) ** 2
                evaluated = sum(
                    int((box_gap2(lo[i], hi[i], lo, hi) < reach2).sum()) * k * k
                    for i in range(len(lo))
                )
                sampled = range(0, m, args.sample)
                one_by_k = sum(
                    int((box_gap2(p, p, lo, hi) < reach2).sum()) * k
                    for p in x[list(sampled)]
                ) / len(sampled)
                kk = evaluated / m
                print(
                    f"{cell:.3f} | {k:2d} | {skin:.3f} | {kk:7.0f} | {per_particle / kk:.2f} |"
                    f" {one_by_k:7.0f} | {per_particle / one_by_k:.2f}"
                )


if __name__ == "__main__":
    main()
