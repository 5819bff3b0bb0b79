# SPDX-License-Identifier: MIT
"""peri_lattice_common.py: the square lattice's own small-strain moduli at a horizon factor,
shared by the peridynamic verification tests (test_peri_uniaxial.py, test_reactions_peri.py)."""
import math


def lattice_moduli(m):
    """(E_m / E, nu_m) of the square lattice at horizon factor m: its bond moments with the
    partial-area weights of the horizon's edge, against the continuum's."""
    M4 = M22 = 0.0
    R = int(m) + 2
    for i in range(-R, R + 1):
        for j in range(-R, R + 1):
            r = math.hypot(i, j)
            if r == 0:
                continue
            b = 1.0 if r <= m - 0.5 else (m + 0.5 - r if r < m + 0.5 else 0.0)
            M4 += b * i ** 4 / r ** 3
            M22 += b * i * i * j * j / r ** 3
    c4, c22 = m ** 3 * math.pi / 4, m ** 3 * math.pi / 12   # continuum moments
    return (M4 - M22 ** 2 / M4) / (c4 - c22 ** 2 / c4), M22 / M4
