#!/bin/sh
# SPDX-License-Identifier: MIT
# compare_trees.sh: bitwise identity of two velum builds (issue 18: a refactoring keeps behaviour
# exactly). Runs every example (config/examples/*.json), every stability scene
# (tests/stability/specs/*.json), the identity-only scenes (tests/identity/specs/*.json:
# peridynamic bending across several of the threads' node chunks) and the bench plate
# (bench/peri_plate_spec.py, each law, fewer steps than the bench) through both builds'
# velum-solve with the same spec files and thread count, then compares each pair of outputs
# with tests/identity/compare_results.py: every result.h5 dataset and attribute bitwise, every
# report.json value except wall/CPU times, and the exit status.
# Every spec of the corpus (tests/specs/{valid,invalid,semantic}/*.json) also goes through both
# builds' `velum-solve --validate`: exit status, the normalized spec and the problem list must be
# byte-identical.
# Prints a table and exits 1 on any difference (2 on a usage or build error).
#
#   sh tests/identity/compare_trees.sh [options] OLD NEW
#
# OLD and NEW are each one of
#   - a build directory (holds bin/velum-solve), used as it is;
#   - a source tree (holds a Makefile): `make -j2 build/bin/velum-solve` there, then its build/;
#   - a git revision of this repository (18897d8, HEAD~1): exported with git archive into the
#     work directory and built there.
# All 32 scenes take about 2.5 minutes of wall time for both builds together on a loaded 2-core
# machine (the longest, stability/scene_fine_lame, about 7 s a side; none needs limiting), the
# 198 corpus validations about 1.5 minutes more (--skip '^validate/' leaves them out).
# Options:
#   --threads N       threads for every run (default 1; both sides run with the same count,
#                     which is what bitwise identity needs: the solver's reductions are fixed
#                     for a given count)
#   --only REGEX      run only the scenes whose name matches REGEX (grep -E), e.g. '^bench/'
#   --skip REGEX      leave out the scenes whose name matches REGEX
#   --plate-steps N   steps of the bench plate (default 100; the bench runs 1000)
#   --plate-n N       lattice of the bench plate, N x N (default 400, the bench's)
#   --work DIR        keep every output under DIR (default: a temporary directory, removed)
# The scenes come from the tree this script lives in, so both builds run the same specs.
set -u
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
PY=/usr/bin/python3
THREADS=1 ONLY="" SKIP="" PLATE_STEPS=100 PLATE_N=400 WORK=""

usage() { awk 'NR > 2 && !/^#/ { exit } NR > 2 { sub(/^# ?/, ""); print }' "$0" >&2; exit 2; }
while [ $# -gt 0 ]; do
    case $1 in
        --threads) THREADS=$2; shift 2 ;;
        --only) ONLY=$2; shift 2 ;;
        --skip) SKIP=$2; shift 2 ;;
        --plate-steps) PLATE_STEPS=$2; shift 2 ;;
        --plate-n) PLATE_N=$2; shift 2 ;;
        --work) WORK=$2; shift 2 ;;
        -h|--help) usage ;;
        --*) echo "compare_trees: unknown option $1" >&2; usage ;;
        *) break ;;
    esac
done
[ $# -eq 2 ] || usage
if [ -z "$WORK" ]; then
    WORK=$(mktemp -d /tmp/velum-identity.XXXXXX)
    trap 'rm -rf "$WORK"' EXIT INT TERM
else
    mkdir -p "$WORK"
fi
WORK=$(cd "$WORK" && pwd)

# resolve_build SIDE ARG: prints the build directory for ARG (building it if needed)
resolve_build() {
    side=$1 arg=$2
    if [ -x "$arg/bin/velum-solve" ]; then
        (cd "$arg" && pwd)
        return 0
    fi
    if [ -f "$arg/Makefile" ]; then
        src=$(cd "$arg" && pwd)
    elif git -C "$ROOT" rev-parse --verify -q "$arg^{commit}" >/dev/null; then
        src=$WORK/src-$side
        rm -rf "$src" && mkdir -p "$src"
        git -C "$ROOT" archive "$arg" | tar -x -C "$src" || return 1
    else
        echo "compare_trees: $arg is neither a build directory, a source tree nor a revision" >&2
        return 1
    fi
    echo "compare_trees: building $side ($arg) in $src/build" >&2
    make -C "$src" -j2 build/bin/velum-solve >"$WORK/build-$side.log" 2>&1 || {
        echo "compare_trees: build of $arg failed; see $WORK/build-$side.log" >&2
        tail -20 "$WORK/build-$side.log" >&2
        return 1
    }
    echo "$src/build"
}

OLD_B=$(resolve_build old "$1") || exit 2
NEW_B=$(resolve_build new "$2") || exit 2

# the scene list: NAME<TAB>SPEC
SCENES=$WORK/scenes.txt
: >"$SCENES"
for f in "$ROOT"/config/examples/*.json; do
    printf 'example/%s\t%s\n' "$(basename "$f" .json)" "$f" >>"$SCENES"
done
for f in "$ROOT"/tests/stability/specs/*.json; do
    printf 'stability/%s\t%s\n' "$(basename "$f" .json)" "$f" >>"$SCENES"
done
for f in "$ROOT"/tests/identity/specs/*.json; do
    printf 'identity/%s\t%s\n' "$(basename "$f" .json)" "$f" >>"$SCENES"
done
mkdir -p "$WORK/specs"
for law in pmb ves eps; do
    $PY "$ROOT/bench/peri_plate_spec.py" "$PLATE_N" "$PLATE_STEPS" "$law" >"$WORK/specs/plate_$law.json"
    printf 'bench/plate_%s\t%s\n' "$law" "$WORK/specs/plate_$law.json" >>"$SCENES"
done
for f in "$ROOT"/tests/specs/valid/*.json "$ROOT"/tests/specs/invalid/*.json "$ROOT"/tests/specs/semantic/*.json; do
    [ -f "$f" ] || continue
    d=$(basename "$(dirname "$f")")
    printf 'validate/%s/%s\t%s\n' "$d" "$(basename "$f" .json)" "$f" >>"$SCENES"
done

# run SIDE BUILD NAME SPEC: one velum-solve run into $WORK/SIDE/NAME/{out,rc,wall,stderr}
# (validate/...: `velum-solve --validate SPEC`, whose stdout and stderr are the result)
run() {
    d=$WORK/$1/$3
    rm -rf "$d" && mkdir -p "$d"
    t0=$(date +%s.%N)
    case $3 in
        validate/*) "$2/bin/velum-solve" --validate "$4" >"$d/stdout" 2>"$d/stderr" ;;
        *) "$2/bin/velum-solve" "$4" --out "$d/out" --quiet --threads "$THREADS" >"$d/stdout" 2>"$d/stderr" ;;
    esac
    echo $? >"$d/rc"
    t1=$(date +%s.%N)
    echo "$t0 $t1" | awk '{printf "%.1f\n", $2 - $1}' >"$d/wall"
}

echo "old: $OLD_B"
echo "new: $NEW_B"
echo "threads: $THREADS, bench plate ${PLATE_N}x$PLATE_N, $PLATE_STEPS steps"
printf '%-40s %4s %4s %7s %7s  %s\n' scene rc.o rc.n wall.o wall.n result
n=0 same=0 diff=0 skipped=0 nval=0
TAB=$(printf '\t')
while IFS=$TAB read -r name spec; do
    if [ -n "$ONLY" ] && ! echo "$name" | grep -Eq -- "$ONLY"; then
        continue
    fi
    if [ -n "$SKIP" ] && echo "$name" | grep -Eq -- "$SKIP"; then
        printf '%-40s %4s %4s %7s %7s  %s\n' "$name" - - - - "skipped (--skip)"
        skipped=$((skipped + 1))
        continue
    fi
    n=$((n + 1))
    run old "$OLD_B" "$name" "$spec"
    run new "$NEW_B" "$name" "$spec"
    case $name in
        validate/*)
            c=0
            : >"$WORK/new/$name/diff"
            for f in rc stdout stderr; do
                cmp -s "$WORK/old/$name/$f" "$WORK/new/$name/$f" || { echo "$f differs" >>"$WORK/new/$name/diff"; c=1; }
            done
            # one line per spec would bury the table: only differences are printed
            if [ $c -eq 0 ]; then
                same=$((same + 1)); nval=$((nval + 1))
                continue
            fi ;;
        *)
            $PY "$HERE/compare_results.py" "$WORK/old/$name/out" "$WORK/new/$name/out" >"$WORK/new/$name/diff" 2>&1
            c=$? ;;
    esac
    if [ $c -eq 0 ]; then
        res=identical
        same=$((same + 1))
    else
        res="DIFFERENT ($(wc -l <"$WORK/new/$name/diff") lines)"
        diff=$((diff + 1))
    fi
    printf '%-40s %4s %4s %7s %7s  %s\n' "$name" "$(cat "$WORK/old/$name/rc")" \
        "$(cat "$WORK/new/$name/rc")" "$(cat "$WORK/old/$name/wall")" "$(cat "$WORK/new/$name/wall")" "$res"
    [ $c -eq 0 ] || sed -n '1,12s/^/    /p' "$WORK/new/$name/diff"
done <"$SCENES"
echo "validate: $nval corpus specs with identical exit status, output and problems (differences listed above)"
echo "$n scenes and specs compared: $same identical, $diff different, $skipped skipped"
[ $diff -eq 0 ] && [ $n -gt 0 ]
