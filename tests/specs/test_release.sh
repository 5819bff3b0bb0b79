#!/bin/sh
# SPDX-License-Identifier: MIT
# test_release.sh: the release files agree on one version (include/velum/version.h): velumd and
# velum-solve --version, CITATION.cff, CHANGELOG.md, report.json and result.h5 of a real run; the
# notices exist; and `make dist` (in a git checkout) packs exactly the committed files under
# velum-VERSION/.
set -u
cd "$(dirname "$0")/../.."
BUILD=${VELUM_BUILD:-build}
fails=0
ok() { echo "ok   $*"; }
bad() { echo "FAIL $*"; fails=$((fails + 1)); }
v=$(sed -n 's/^#define VL_VERSION "\(.*\)"/\1/p' include/velum/version.h)
echo "$v" | grep -Eq '^[0-9]+\.[0-9]+\.[0-9]+$' && ok "version.h says $v" || bad "version.h's VL_VERSION '$v' is not MAJOR.MINOR.PATCH"
[ "$(grep -rl --include='*.h' --include='*.c' '#define VL_VERSION' include solver server | wc -l)" = 1 ] &&
    ok "VL_VERSION is defined in one place" || bad "VL_VERSION is defined more than once"
[ "$("$BUILD/bin/velum-solve" --version)" = "velum-solve $v" ] && ok "velum-solve --version" || bad "velum-solve --version: $("$BUILD/bin/velum-solve" --version 2>&1)"
[ "$("$BUILD/bin/velumd" --version)" = "velumd $v" ] && ok "velumd --version" || bad "velumd --version: $("$BUILD/bin/velumd" --version 2>&1)"
grep -q "^version: \"\{0,1\}$v\"\{0,1\}\$" CITATION.cff && ok "CITATION.cff version" || bad "CITATION.cff does not say version $v"
grep -q "^cff-version: 1.2.0" CITATION.cff && ok "CITATION.cff is CFF 1.2.0" || bad "CITATION.cff lacks cff-version 1.2.0"
grep -q "^## \[$v\]" CHANGELOG.md && ok "CHANGELOG.md has [$v]" || bad "CHANGELOG.md has no '## [$v]' section"
grep -q "version = {$v}" README.md && ok "README's BibTeX version" || bad "README's BibTeX entry does not say version $v"
grep -q '^MIT License' LICENSE && ok "LICENSE is MIT" || bad "LICENSE"
for dep in jansson SQLite HDF5 libmicrohttpd OpenMP; do
    grep -q "$dep" THIRD-PARTY.md && ok "THIRD-PARTY.md names $dep" || bad "THIRD-PARTY.md does not name $dep"
done
grep -q '^## How to cite' README.md && ok "README has How to cite" || bad "README lacks a 'How to cite' section"
grep -q '^## License' README.md && ok "README has License" || bad "README lacks a 'License' section"

# a real run: report.json and result.h5 carry the version
tmp=$(mktemp -d /tmp/velum-release.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
cat >"$tmp/spec.json" <<'SPEC'
{"name": "release check", "model": "membrane",
 "geometry": {"shape": "annulus", "inner_radius": 0.1, "outer_radius": 0.5, "cells": [4, 16]},
 "material": {"law": "neo_hookean", "shear_modulus": 4.0e5, "thickness": 1.0e-4},
 "boundary": [{"edge": "outer", "type": "fixed"}, {"edge": "inner", "type": "rotate", "angle": 0.02}]}
SPEC
if "$BUILD/bin/velum-solve" "$tmp/spec.json" --out "$tmp/out" --quiet >"$tmp/log" 2>&1; then
    rv=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["velum_version"])' "$tmp/out/report.json")
    [ "$rv" = "$v" ] && ok "report.json velum_version" || bad "report.json velum_version '$rv'"
    hv=$(h5dump -a /velum_version "$tmp/out/result.h5" | sed -n 's/.*(0): "\(.*\)".*/\1/p')
    [ "$hv" = "$v" ] && ok "result.h5 velum_version" || bad "result.h5 velum_version '$hv'"
else
    bad "the check run failed: $(tail -n 3 "$tmp/log")"
fi

# make dist packs exactly the committed files (only where there is a git checkout to compare)
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
    make -s dist BUILD="$tmp/b" >/dev/null 2>&1 || bad "make dist failed"
    tar -tzf "$tmp/b/velum-$v.tar.gz" | grep -v '/$' | sed "s|^velum-$v/||" | sort >"$tmp/tar.lst"
    git ls-files | sort >"$tmp/git.lst"
    if cmp -s "$tmp/tar.lst" "$tmp/git.lst"; then
        ok "make dist packs the $(wc -l <"$tmp/git.lst") committed files under velum-$v/"
    else
        bad "make dist's file list differs from git ls-files: $(diff "$tmp/git.lst" "$tmp/tar.lst" | head -5)"
    fi
else
    ok "not a git checkout: the tarball's own contents were checked by distcheck"
fi
[ $fails -eq 0 ]
