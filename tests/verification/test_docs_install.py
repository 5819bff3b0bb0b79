#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""The man pages render cleanly and the systemd unit verifies (issue 9).

- docs/man/velumd.8 and docs/man/velum-solve.1: `groff -man -Tutf8 -ww -z` (every warning on)
  prints nothing; the rendered page has NAME, SYNOPSIS, DESCRIPTION, OPTIONS, EXIT STATUS and
  SEE ALSO; every flag that the program's own usage text (velumd --help, velum-solve with no
  arguments) lists appears in the page, so a new flag cannot go undocumented.
- config/velumd.service: `systemd-analyze verify` in a scratch root (--root, with the host's
  unit directory copied in, velumd and velum-solve at /usr/local/bin as `make install` puts
  them, --man=no because the pages are not installed there) prints nothing, and the unit has
  the settings the service relies on: User, ExecStart with --config, Restart=on-failure,
  KillMode=mixed, NoNewPrivileges, ProtectSystem=strict, ReadWritePaths of the data folder,
  PrivateTmp.

Each part is skipped (with its reason) when its tool is missing; exit 77 when nothing could
be checked. Under CI=true a skipped part is a failure (systemd, for systemd-analyze, is in the
test packages).
Exit 0 pass, 1 fail.
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("VELUM_BUILD", "build")
BIN = os.path.join(ROOT, BUILD, "bin")
FAILS = []
SKIPS = []
CHECKED = []


def check(cond, what):
    CHECKED.append(what)
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        FAILS.append(what)


def usage_flags(prog, args):
    exe = os.path.join(BIN, prog)
    if not os.access(exe, os.X_OK):
        return None
    r = subprocess.run([exe] + args, capture_output=True, text=True, timeout=30)
    return sorted(set(re.findall(r"--[a-z][a-z-]+", r.stdout + r.stderr)))


def man_pages():
    if shutil.which("groff") is None:
        SKIPS.append("groff not installed (Debian package groff-base)")
        return
    for page, prog, args in (("velumd.8", "velumd", ["--help"]),
                             ("velum-solve.1", "velum-solve", [])):
        path = os.path.join(ROOT, "docs", "man", page)
        if not os.path.exists(path):
            check(False, "docs/man/%s exists" % page)
            continue
        r = subprocess.run(["groff", "-man", "-Tutf8", "-ww", "-z", path], capture_output=True,
                           text=True)
        check(r.returncode == 0 and r.stderr.strip() == "",
              "%s renders without warnings %s" % (page, r.stderr.strip()[:300]))
        r = subprocess.run(["groff", "-man", "-Tutf8", "-P-c", "-P-b", "-P-u", path],
                           capture_output=True, text=True)
        text = r.stdout
        for sec in ("NAME", "SYNOPSIS", "DESCRIPTION", "OPTIONS", "EXIT STATUS", "SEE ALSO"):
            check(re.search(r"^%s$" % sec, text, flags=re.M) is not None, "%s has %s" % (page, sec))
        flags = usage_flags(prog, args)
        if flags is None:
            SKIPS.append("%s not built: its flags are not compared with %s" % (prog, page))
            continue
        plain = text.replace("\u2010", "-").replace("\u2212", "-")
        plain = re.sub(r"-\n\s*", "-", plain)  # hyphenated line ends
        for fl in flags:
            if fl == "--help":
                continue
            check(fl in plain, "%s documents %s (from %s's usage)" % (page, fl, prog))


def unit():
    path = os.path.join(ROOT, "config", "velumd.service")
    if not os.path.exists(path):
        check(False, "config/velumd.service exists")
        return
    text = open(path, encoding="utf-8").read()
    for rx, what in ((r"^User=\S+", "User="),
                     (r"^ExecStart=\S*velumd .*--config \S+", "ExecStart with --config"),
                     (r"^Restart=on-failure$", "Restart=on-failure"),
                     (r"^KillMode=mixed$", "KillMode=mixed (SIGTERM drains; workers are not killed first)"),
                     (r"^NoNewPrivileges=yes$", "NoNewPrivileges=yes"),
                     (r"^ProtectSystem=strict$", "ProtectSystem=strict"),
                     (r"^ReadWritePaths=\S+", "ReadWritePaths"),
                     (r"^PrivateTmp=yes$", "PrivateTmp=yes")):
        check(re.search(rx, text, flags=re.M) is not None, "velumd.service has %s" % what)
    data = re.search(r"--data (\S+)", text)
    rw = re.search(r"^ReadWritePaths=(.*)$", text, flags=re.M)
    check(data is not None and rw is not None and data.group(1) in rw.group(1).split(),
          "the data folder of ExecStart is writable (ReadWritePaths)")
    sa = shutil.which("systemd-analyze")
    units = next((d for d in ("/lib/systemd/system", "/usr/lib/systemd/system")
                  if os.path.exists(os.path.join(d, "sysinit.target"))), None)
    if sa is None or units is None:
        SKIPS.append("systemd-analyze or the system unit directory is missing: unit not verified")
        return
    tmp = tempfile.mkdtemp(prefix="velum-unit-")
    try:
        ubin = os.path.join(tmp, "usr", "local", "bin")
        os.makedirs(ubin)
        for prog in ("velumd", "velum-solve"):
            exe = os.path.join(BIN, prog)
            if not os.access(exe, os.X_OK):
                SKIPS.append("%s not built: unit not verified" % prog)
                return
            shutil.copy(exe, ubin)
        shutil.copytree(units, os.path.join(tmp, units.lstrip("/")), symlinks=True)
        etc = os.path.join(tmp, "etc", "systemd", "system")
        os.makedirs(etc)
        shutil.copy(path, etc)
        r = subprocess.run([sa, "verify", "--man=no", "--root=" + tmp, "velumd.service"],
                           capture_output=True, text=True, timeout=60)
        out = (r.stdout + r.stderr).strip()
        check(r.returncode == 0 and out == "", "systemd-analyze verify velumd.service %s" % out[:400])
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def main():
    man_pages()
    unit()
    for s in SKIPS:
        print("skip " + s)
    if SKIPS and os.environ.get("CI") == "true":
        # a part that could not be checked fails under CI=true, as a skipped test does
        FAILS.extend("skipped under CI=true: " + s for s in SKIPS)
    if FAILS:
        print("%d check(s) failed" % len(FAILS))
        return 1
    if not CHECKED:
        print("nothing could be checked: " + "; ".join(SKIPS))
        return 77
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
