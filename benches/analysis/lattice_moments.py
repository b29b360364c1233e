#!/usr/bin/env python3
"""Discrete moments of springsph's kernels on a cubic lattice (spacing d = 1, support h).

M0 = d^3 sum_j W(r_ij): the lattice's density sum per unit mass density (1 in the continuum);
M1 = d^3 sum_j (y_j - y_i) dW/dy_i: the lattice's gradient of a linear field (1 in the
continuum). Masses are calibrated on the rest lattice with poly6 (m = rho0 / sum_j W_poly6,
`sampling::lattice_mass`), so a particle's volume is d^3 / M0_poly6; in the interior the
symmetric pressure force then balances gravity with a pressure gradient M0_poly6 / M1 times
rho0 g. IISPH's cubic spline is scaled to poly6's density sum (`ScaledCubic`), so its ratio is
M0_cubic / M1_cubic. Usage: python3 benches/analysis/lattice_moments.py
"""
import math


def kernels(h):
    """Poly6 and the cubic spline (values), spiky and the cubic spline (dW/dr), support h."""
    poly6 = lambda r: 315 / (64 * math.pi * h**9) * (h * h - r * r) ** 3 if r < h else 0.0
    dspiky = lambda r: -45 / (math.pi * h**6) * (h - r) ** 2 if r < h else 0.0
    k = 8 / (math.pi * h**3)

    def cubic(r):
        q = r / h
        if q >= 1:
            return 0.0
        return k * (6 * (q**3 - q**2) + 1) if q <= 0.5 else k * 2 * (1 - q) ** 3

    def dcubic(r):
        q = r / h
        if q >= 1:
            return 0.0
        return k * 6 * (3 * q * q - 2 * q) / h if q <= 0.5 else -k * 6 * (1 - q) ** 2 / h

    return poly6, dspiky, cubic, dcubic


def main():
    print("h/d  M0 poly6  M0 cubic  M1 spiky  M1 cubic  WCSPH gradient  IISPH gradient")
    for hd in (2.0, 3.0, 4.0, 6.0):
        poly6, dspiky, cubic, dcubic = kernels(hd)
        reach = int(math.ceil(hd))
        m0p = m0c = m1s = m1c = 0.0
        for x in range(-reach, reach + 1):
            for y in range(-reach, reach + 1):
                for z in range(-reach, reach + 1):
                    r = math.sqrt(x * x + y * y + z * z)
                    m0p += poly6(r)
                    m0c += cubic(r)
                    if r > 0:
                        # (y_j - y_i) dW/dy_i with y_j - y_i = y: dW/dy_i = -W'(r) y / r.
                        m1s += -dspiky(r) * y * y / r
                        m1c += -dcubic(r) * y * y / r
        print(f"{hd:3.0f}  {m0p:8.4f}  {m0c:8.4f}  {m1s:8.4f}  {m1c:8.4f}  "
              f"{m0p / m1s:14.4f}  {m0c / m1c:14.4f}")


if __name__ == "__main__":
    main()
