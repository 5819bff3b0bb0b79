#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""peri_scene_spec.py SCENE N STEPS: prints the velum spec of one row of the scene matrix
(bench/peri_scenes.sh): the bench plate of bench/peri_plate_spec.py (N x N nodes, spacing 0.5 mm,
horizon 3.015 spacings, dt 1e-7 s, STEPS steps) with elastic bonds (no critical stretch) and
one feature added. SCENES lists them with the features each row carries; the numbers are
moderate so that 200 steps stay well inside the elastic range of the plate, not tuned to any
speed. Run without arguments it lists the scene names."""
import json
import subprocess
import sys
import os

HERE = os.path.dirname(os.path.abspath(__file__))

# scene -> (law of peri_plate_spec.py, features of the row, what it adds to the spec)
SCENES = {
    "bare": ("pmb", "elastic bonds only", {}),
    "fixed": ("pmb", "fixed left edge (one node column)",
              {"boundary": [{"edge": "left", "type": "fixed"}]}),
    "velocity": ("pmb", "left edge at constant velocity (-0.05, 0, 0) m/s",
                 {"boundary": [{"edge": "left", "type": "velocity", "value": [-0.05, 0, 0]}]}),
    "harmonic": ("pmb", "left edge at harmonic velocity, amplitude 0.05 m/s, period 10 us",
                 {"boundary": [{"edge": "left", "type": "velocity", "value": [-0.05, 0, 0],
                                "period": 1e-5}]}),
    "traction": ("pmb", "dead traction 1000 N/m normal on the right edge",
                 {"loads": [{"type": "traction", "edge": "right", "normal": 1000.0}]}),
    "gravity": ("pmb", "gravity (0, 0, -9.81) m/s^2",
                {"loads": [{"type": "gravity", "value": [0, 0, -9.81]}]}),
    "pressure": ("pmb", "follower pressure 1 kPa",
                 {"loads": [{"type": "pressure", "value": 1000.0}]}),
    "press_held": ("pmb", "follower pressure 1 kPa, left edge fixed",
                   {"loads": [{"type": "pressure", "value": 1000.0}],
                    "boundary": [{"edge": "left", "type": "fixed"}]}),
    "notch": ("pmb", "notch from the left edge, a quarter of the width, at mid height", None),
    "fracture": ("pmb", "critical stretch 5e-4 (the LAMMPS peri/pmb plate)", None),
    "viscoelastic": ("ves", "viscoelastic (SLS) bonds + critical stretch (peri/ves)", None),
    "plastic": ("eps", "plastic bonds (yield at 1 GPa) + critical stretch (peri/eps)", None),
    "bending": ("pmb", "bond-pair bending", None),
    "conduction": ("pmb", "conduction temperature (left edge 400 K, sunlight), expansion 1e-5/K",
                   None),
    "impactor": ("pmb", "rigid sphere (r 2 mm, 10 g) at 20 m/s onto the middle", None),
}


def spec(scene, n, steps):
    law, _, extra = SCENES[scene]
    out = subprocess.run([sys.executable, os.path.join(HERE, "peri_plate_spec.py"), str(n),
                          str(steps), law], check=True, capture_output=True, text=True).stdout
    s = json.loads(out)
    s["name"] = "scene matrix: %s (%dx%d)" % (scene, n, n)
    mat = s["material"]
    w = s["geometry"]["width"]
    if scene not in ("fracture", "viscoelastic", "plastic"):
        del mat["critical_stretch"]
    if extra:
        s.update(json.loads(json.dumps(extra)))
    if scene == "notch":
        s["geometry"]["notches"] = [{"from": [0.0, 0.5 * w], "to": [0.25 * w, 0.5 * w]}]
    elif scene == "bending":
        mat["bending"] = True
    elif scene == "conduction":
        mat["expansion"] = 1e-5
        mat["conductivity"] = 1.0
        s["temperature"] = {"type": "conduction", "solar_flux": 1361.0, "absorptivity": 0.3,
                            "emissivity_front": 0.5, "emissivity_back": 0.5,
                            "edges": [{"edge": "left", "type": "temperature", "value": 400.0}]}
    elif scene == "impactor":
        r = 0.002
        s["loads"] = [{"type": "impactor", "radius": r, "mass": 0.01,
                       "position": [0.5 * w, 0.5 * w, r + 2e-5], "velocity": [0, 0, -20.0]}]
    return s


if __name__ == "__main__":
    if len(sys.argv) < 4:
        for k, v in SCENES.items():
            print("%s\t%s" % (k, v[1]))
        sys.exit(0)
    print(json.dumps(spec(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))))
