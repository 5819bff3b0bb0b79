# SPDX-License-Identifier: MIT
"""faultwalk.py: what the fault-site walks share (test_fault_sites.py for velum-solve,
test_fault_queue.py for velumd's job store; velum/fault.h, docs/dev/house.md "Fault injection").

A walk first runs the program normally with VELUM_FAULT_COUNTS to count the calls at each site,
then runs it once for each k of each site with VELUM_FAULT=SITE:K. This module holds the build
folder's lookup, the valgrind command, the counts file's reader, the k of a site to walk, the
site loop with its "never reached" check and the closing summary; each test keeps its own runs
and checks."""
import os

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
# valgrind memcheck: definite and indirect leaks and invalid accesses make the exit status 99
VG = ["valgrind", "--quiet", "--error-exitcode=99", "--leak-check=full",
      "--errors-for-leak-kinds=definite,indirect"]
# VELUM_FAULT_VALGRIND=all: every k under valgrind, not only the first and the last of a site
VALGRIND_ALL = os.environ.get("VELUM_FAULT_VALGRIND") == "all"


def build_dir():
    """The build folder under test: VELUM_BUILD (relative to the tree) or build/."""
    build = os.environ.get("VELUM_BUILD", os.path.join(ROOT, "build"))
    return build if os.path.isabs(build) else os.path.join(ROOT, build)


def read_counts(path):
    """The calls per site a run wrote to VELUM_FAULT_COUNTS ({} when it wrote none)."""
    if not os.path.exists(path):
        return {}
    return dict((l.split()[0], int(l.split()[1])) for l in open(path))


def walk(sites, counts, fails, strides=None, prefix=""):
    """Yields (site, n, ks) for each site: its n calls of the normal run and the k to fail,
    every stride-th from 1 and always n (strides: site -> stride, default 1). A site the normal
    run never reaches is a failure."""
    for site in sites:
        n = counts.get(site, 0)
        if n == 0:
            fails.append("%ssite %s is never reached" % (prefix, site))
        yield site, n, sorted(set(range(1, n + 1, (strides or {}).get(site, 1))) | ({n} if n else set()))


def finish(fails, runs, ok_line):
    """Prints the first 40 failures and a summary, or ok_line; the exit status."""
    for f in fails[:40]:
        print("FAIL " + f)
    if fails:
        print("%d failures in %d runs" % (len(fails), runs))
        return 1
    print("ok   " + ok_line)
    return 0
