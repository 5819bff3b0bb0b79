#!/bin/sh
# SPDX-License-Identifier: MIT
# distcheck.sh TARBALL: unpacks a `make dist` tarball in a fresh folder (no .git, no build tree)
# and runs `make test` there, as a packager or a user without git would; `make distcheck` runs it
# and .ci/run runs that. Exit status: make test's. The folder is removed whatever happens.
set -eu
tarball=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
name=$(basename "$tarball" .tar.gz)
work=$(mktemp -d /tmp/velum-distcheck.XXXXXX)
trap 'rm -rf "$work"' EXIT
trap 'exit 1' INT TERM
tar -xzf "$tarball" -C "$work"
[ -d "$work/$name" ] || { echo "distcheck: $tarball does not unpack into $name/"; exit 1; }
[ ! -e "$work/$name/.git" ] || { echo "distcheck: the tarball carries .git"; exit 1; }
cd "$work/$name"
echo "distcheck: make test in $work/$name"
make test
