#!/bin/sh
# SPDX-License-Identifier: MIT
# test_valgrind.sh: velum-solve on two small specs (a membrane and a peridynamic plate) and the
# scene unit test under valgrind memcheck: any invalid read or write, use of an uninitialised
# value, invalid free or definitely lost block fails the test (--error-exitcode). Complements
# `make check` (ASan/UBSan): valgrind sees the real, uninstrumented binaries and their
# libraries (HDF5, jansson, libgomp). Skips (77) when valgrind is not installed.
set -u
cd "$(dirname "$0")/../.."
BUILD=${VELUM_BUILD:-build}
case $BUILD in build-san*) echo "skip: valgrind does not run ASan binaries ($BUILD)"; exit 77 ;; esac
command -v valgrind >/dev/null 2>&1 || { echo "skip: valgrind is not installed (Debian: valgrind)"; exit 77; }
S=$BUILD/bin/velum-solve
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
VG="valgrind --quiet --error-exitcode=99 --leak-check=full --errors-for-leak-kinds=definite --track-origins=yes"
fail=0
run() { # name command...
    name=$1
    shift
    if OMP_NUM_THREADS=1 $VG "$@" >"$T/$name.out" 2>"$T/$name.err"; then
        echo "ok   $name: valgrind clean"
    else
        rc=$?
        if [ $rc -eq 99 ]; then
            echo "FAIL $name: valgrind found errors"
        else
            echo "FAIL $name: exit $rc"
        fi
        tail -n 40 "$T/$name.err"
        fail=1
    fi
}
cat >"$T/peri.json" <<'J'
{"model": "peridynamic",
 "geometry": {"shape": "rectangle", "width": 0.02, "height": 0.01, "spacing": 0.001},
 "material": {"law": "bond_based", "young": 1e9, "density": 1000, "thickness": 1e-3,
              "horizon_factor": 3.015, "critical_stretch": 0.01},
 "boundary": [{"edge": "left", "type": "fixed"}, {"edge": "right", "type": "velocity", "value": [0.5, 0, 0]}],
 "solver": {"end_time": 2e-6}, "output": {"frames": 2}}
J
run membrane "$S" tests/api/specs/quick.json --out "$T/m" --quiet
run peridynamic "$S" "$T/peri.json" --out "$T/p" --quiet
run unit_scene "$BUILD/tests/test_scene"
[ -s "$T/m/result.h5" ] || { echo "FAIL membrane: no result.h5"; fail=1; }
[ -s "$T/p/result.h5" ] || { echo "FAIL peridynamic: no result.h5"; fail=1; }
exit $fail
