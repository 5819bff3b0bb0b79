#!/bin/sh
# SPDX-License-Identifier: MIT
# compare_previews.sh OLD_BUILD NEW_BUILD: preview.svg byte for byte from two builds (issue 18).
# Builds tests/identity/preview_cases.c against each build directory's libvelum.a (with this
# tree's headers: velum/preview.h is the interface both must share), runs both into a temporary
# directory and compares every preview.svg. The scene corpus of compare_trees.sh draws only
# the previews its scenes make; these cases reach merged grids, segment blocks, non-finite
# values, empty inputs and studies. Exit 0 identical, 1 different, 2 usage or build error.
set -u
[ $# -eq 2 ] || { echo "usage: compare_previews.sh OLD_BUILD NEW_BUILD" >&2; exit 2; }
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
WORK=$(mktemp -d /tmp/velum-previews.XXXXXX)
trap 'rm -rf "$WORK"' EXIT INT TERM
CFLAGS="-std=c11 -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE -O2 -I$ROOT/include"
# the serial HDF5 by name where it exists, as the Makefile does (plain hdf5.pc may be the MPI one)
PC=hdf5
pkg-config --exists hdf5-serial 2>/dev/null && PC=hdf5-serial
LIBS="-ljansson $(pkg-config --libs $PC 2>/dev/null || echo -lhdf5) -fopenmp -lm"
for side in old new; do
    [ $side = old ] && B=$1 || B=$2
    [ -f "$B/libvelum.a" ] || { echo "compare_previews: no $B/libvelum.a" >&2; exit 2; }
    # shellcheck disable=SC2086
    cc $CFLAGS -o "$WORK/cases-$side" "$HERE/preview_cases.c" "$B/libvelum.a" $LIBS ||
        { echo "compare_previews: cannot build against $B" >&2; exit 2; }
    mkdir -p "$WORK/$side"
    "$WORK/cases-$side" "$WORK/$side" || { echo "compare_previews: a $side writer failed" >&2; exit 1; }
done
n=$(ls "$WORK/old" | wc -l)
if diff -r "$WORK/old" "$WORK/new" >"$WORK/diff"; then
    echo "compare_previews: $n previews identical"
    exit 0
fi
grep -E '^(Only|Binary|diff)' "$WORK/diff" | head -20
echo "compare_previews: previews differ"
exit 1
