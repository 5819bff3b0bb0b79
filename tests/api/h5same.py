# SPDX-License-Identifier: MIT
"""h5same.py A.h5 B.h5: exit 0 when every dataset of the two result files is bitwise the same
(the /history wall_seconds column aside), else 1 with the names that differ. Used by
tests/api/test_api_resume.sh to compare a resumed job with an uninterrupted run."""
import sys

import h5py


def datasets(path):
    out = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda n, o: out.__setitem__(n, o[...]) if isinstance(o, h5py.Dataset) else None)
    return out


a, b = datasets(sys.argv[1]), datasets(sys.argv[2])
bad = sorted(set(a) ^ set(b))
for k in set(a) & set(b):
    x, y = a[k], b[k]
    if x.dtype.names:
        bad += [k + "." + m for m in x.dtype.names
                if m != "wall_seconds" and x[m].tobytes() != y[m].tobytes()]
    elif x.tobytes() != y.tobytes():
        bad.append(k)
if bad:
    print("differ:", ", ".join(bad))
    sys.exit(1)
