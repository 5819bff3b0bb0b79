#!/bin/sh
# SPDX-License-Identifier: MIT
# test_standalone.sh: the repository stands alone (issue 18): no file cites the notes outside it
# (the shared notes folder beside the checkout, the contract file kept there) or a path of a
# development machine (the work folder, a home or root's folder): PAT below spells them.
# The REST API, job spec and result layout are stated in docs/api.md, docs/job-spec.md and
# docs/results.md; the benches' peer inputs are in bench/anchors/. Every tracked file is searched
# (git grep; grep -r over the tree when it is not a git checkout). The patterns are written so that
# they do not match this file's own text, which is searched too.
set -u
cd "$(dirname "$0")/../.."
PAT='\.\./shared|contract[.]md|/wor[k]/|/home/[a-z]|/roo[t]/'
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
    hits=$(git grep -n -I -E "$PAT" -- . 2>/dev/null)
    n=$(git ls-files | wc -l)
else
    hits=$(grep -rn -I -E "$PAT" --exclude-dir=build --exclude-dir='build-*' --exclude-dir=node_modules . 2>/dev/null)
    n=$(find . -type f -not -path './build*' | wc -l)
fi
[ "$n" -gt 100 ] || { echo "FAIL only $n files searched"; exit 1; }
if [ -n "$hits" ]; then
    echo "FAIL files cite something outside the repository:"
    echo "$hits" | head -40
    exit 1
fi
echo "ok   $n files, none cites a file outside the repository or a machine path"
