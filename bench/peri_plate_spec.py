#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""peri_plate_spec.py N STEPS LAW [PULSE_STEPS]: prints the velum spec of the LAMMPS PERI plate of
bench/anchors/lammps/in.plate.bench (bench/peri_vs_lammps.sh, bench/peri_step_cpu.sh): the
same lattice (N x N, spacing a = 0.5 mm), horizon 3.015 a, micromodulus (thickness = spacing, so
V = a^3 and c = 9E/(pi h delta^3) = 18K/(pi delta^4) with E = 2K/3.015), critical stretch 5e-4,
dt 1e-7 s and STEPS steps. LAW: pmb (elastic+fracture), ves (viscoelastic), eps (plastic, yield
at 1 GPa). The pulse: LAMMPS gives a Gaussian velocity of 0.2 m/s, velum an out-of-plane bump of
the displacement that pulse makes over PULSE_STEPS steps (default STEPS): 0.2 m/s x PULSE_STEPS
x dt."""
import json
import sys

N, steps, law = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
pulse = int(sys.argv[4]) if len(sys.argv) > 4 else steps
a, m, K = 5e-4, 3.015, 14.9e9
E = 2.0 * K / m
mat = {"law": "bond_based", "young": E, "density": 2200, "thickness": a, "horizon_factor": m,
       "critical_stretch": 5e-4}
if law == "ves":
    mat["viscoelastic"] = {"relaxed_fraction": 0.5, "relaxation_time": 1e-3}
if law == "eps":
    mat["plastic"] = {"yield_stretch": 1.0e9 / E, "hardening": 0.0}
print(json.dumps({"model": "peridynamic", "name": "LAMMPS PERI plate %dx%d (%s)" % (N, N, law),
    "geometry": {"shape": "rectangle", "width": N * a, "height": N * a, "spacing": a},
    "material": mat, "initial": {"perturbation": 0.2 * pulse * 1e-7},
    "solver": {"end_time": steps * 1e-7, "dt": 1e-7}, "output": {"frames": 1, "fields": ["position"]}}))
