#!/bin/sh
# SPDX-License-Identifier: MIT
# test_spdx.sh: every source, header, script and test file carries the MIT SPDX line in its first
# three lines, and LICENSE is the MIT text (config/spdx.py --check; `make spdx` adds missing lines).
set -u
cd "$(dirname "$0")/../.."
rc=0
grep -q '^MIT License$' LICENSE || { echo "FAIL LICENSE is not the MIT text"; rc=1; }
python3 config/spdx.py --check || rc=1
# the check must see the tree: a listing of no files would pass vacuously
n=$(python3 -c 'import sys; sys.path.insert(0, "config"); import spdx; print(len(list(spdx.sources())))')
[ "$n" -gt 100 ] || { echo "FAIL only $n source files found"; rc=1; }
echo "$n source files checked"
exit $rc
