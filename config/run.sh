#!/bin/sh
# SPDX-License-Identifier: MIT
# run.sh: `make run` after deps and build: starts velumd in the foreground with its embedded
# defaults (127.0.0.1:8080, data in ./var, one worker per core; flags given to it, from
# `make run VELUMD_ARGS=...`, go to velumd), or with VELUM_RUN=example runs one example scene
# through velum-solve and says where its result is.
set -eu
cd "$(dirname "$0")/.."
BUILD=${VELUM_BUILD:-build}
if [ "${VELUM_RUN:-daemon}" = "example" ] || [ ! -x "$BUILD/bin/velumd" ]; then
    out=var/example-twisted-annulus
    mkdir -p "$out"
    "$BUILD/bin/velum-solve" config/examples/twisted_annulus.json --out "$out"
    echo "result: $out/result.h5 (open $out/result.xdmf in ParaView; report in $out/report.json)"
    exit 0
fi
[ $# -eq 0 ] || echo "velumd: flags $*"
cat <<MSG
velumd: starting on http://127.0.0.1:8080 unless the flags say otherwise (data in ./var,
its address in ./var/velumd.addr; Ctrl-C stops it). Try:
  curl -s -X POST -H 'Content-Type: application/json' --data @config/examples/twisted_annulus.json http://127.0.0.1:8080/v1/jobs
  curl -s http://127.0.0.1:8080/v1/jobs
MSG
exec "$BUILD/bin/velumd" "$@"
