# SPDX-License-Identifier: MIT
"""test_fault_queue.py: velumd's job store under a failure at every SQLite fault-injection site
(issue 18 item 5; velum/fault.h: sqlite_prepare, sqlite_step, sqlite_commit).

A seed data folder holds a real database with one finished job and one job left running by a
daemon that died (as one that died between its claim and the worker's start leaves it). Each run
copies the seed and starts the real velumd on a free loopback port with the real velum-solve;
velumd recovers the running job at start (requeue), claims and runs it, takes two submissions
over HTTP (which it claims and finishes), answers a job read, and is stopped with SIGTERM.

A normal run first counts the calls at each site (VELUM_FAULT_COUNTS). Then for each site and
each k from 1 to its count N, velumd runs with VELUM_FAULT=SITE:K (the k-th call and every later
one at that site fail, as a full disk or a dying disk stays so) and the test checks:
  - a clean error: every HTTP answer is the expected success or a 5xx problem+json (no reset,
    no other status); velumd exits 0 after SIGTERM, or 1 with a startup_failed line when the
    failure hit its start (opening or recovering the database); no signal; when the fault
    fired, the log has a db_error line with the message and its trace ("srv_sql_...:N <- ...");
  - no lost job: after a restart without faults, every submission that was answered 202 is
    there (GET 200, its spec.json served), and so are the seed's two jobs;
  - the database is whole: PRAGMA integrity_check answers ok (after the faulty run, before the
    restart);
  - no leak: valgrind memcheck (definite and indirect leaks, invalid accesses) on velumd for the
    first and the last k of every site, and every k with VELUM_FAULT_VALGRIND=all; with
    VELUM_BUILD=build-san (an ASan build of velumd) every faulty run is under LeakSanitizer.
VELUM_FAULT_SITES="sqlite_commit" walks only the sites named.

The number of calls would depend on timing in two ways. A running job's progress is written
(a commit) at most once per progress_interval: velumd runs with progress_interval = 60 s, so a
quick job's progress is written once, as its worker ends, and the commits are the same in every
run. The webhook thread looks for due deliveries every 0.2 s (a prepare and a step each time)
for as long as velumd runs, so a run that takes longer makes more of those calls, and a k near N
may lie beyond the calls a faulty run has made by the time its jobs are finished: a faulty run
is kept running after its scenario until its fault has fired (the log's db_error line) or
velumd has exited. So every k is reached, and the fault must fire in every run of every site.
"""
import http.client
import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from faultwalk import ROOT, VALGRIND_ALL, VG, build_dir, finish, read_counts, walk  # noqa: E402

BUILD = build_dir()
VELUMD = os.path.join(BUILD, "bin", "velumd")
SOLVE = os.path.join(BUILD, "bin", "velum-solve")
QUICK = open(os.path.join(ROOT, "tests", "api", "specs", "quick.json"), "rb").read()
SITES = os.environ.get("VELUM_FAULT_SITES", "sqlite_prepare sqlite_step sqlite_commit").split()
SAN = "build-san" in BUILD
TERMINAL = ("succeeded", "failed", "canceled")
# a running job's progress is written at most once per progress_interval, so the commits of a
# run would grow with the time its jobs take; at 60 s (the most) a quick job's progress is
# written once, when its worker ends, and the commits of a run are the same in every run
CONF = "progress_interval = 60\n"


class Daemon:
    def __init__(self, data, env_extra=None, valgrind=False):
        self.data = data
        addr = os.path.join(data, "velumd.addr")
        if os.path.exists(addr):
            os.unlink(addr)
        self.logpath = data + ".log"
        self.log = open(self.logpath, "ab")
        env = dict(os.environ, **(env_extra or {}))
        conf = data + ".conf"
        with open(conf, "w") as f:
            f.write(CONF)
        cmd = [VELUMD, "--data", data, "--listen", "127.0.0.1:0", "--solver", SOLVE,
               "--workers", "1", "--config", conf]
        self.p = subprocess.Popen((VG if valgrind else []) + cmd, stdout=self.log,
                                  stderr=self.log, env=env)
        self.port = None
        t0 = time.time()
        while time.time() - t0 < (120 if valgrind else 20):
            if os.path.exists(addr) and os.path.getsize(addr) > 0:
                self.port = int(open(addr).read().strip().rsplit(":", 1)[1])
                return
            if self.p.poll() is not None:
                return  # exited at start: the caller checks how
            time.sleep(0.05)
        raise SystemExit("velumd did not start: " + open(self.logpath).read()[-2000:])

    def req(self, method, path, body=None, timeout=60):
        c = http.client.HTTPConnection("127.0.0.1", self.port, timeout=timeout)
        try:
            hdr = {"Content-Type": "application/json"} if body is not None else {}
            c.request(method, path, body=body, headers=hdr)
            r = c.getresponse()
            return r.status, r.getheader("Content-Type", ""), r.read()
        finally:
            c.close()

    def stop(self, timeout=120):
        if self.p.poll() is None:
            self.p.send_signal(signal.SIGTERM)
            try:
                self.p.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.p.kill()
                self.p.wait()
                self.log.close()
                return None
        self.log.close()
        return self.p.returncode


def answer_ok(tag, what, st, ctype, body, want, fails):
    """A success (want) or a 5xx problem+json; anything else is a failure."""
    if st == want:
        return True
    if 500 <= st < 600 and ctype.startswith("application/problem+json"):
        try:
            json.loads(body)["type"]
            return False
        except (ValueError, KeyError, TypeError):
            pass
    fails.append("%s: %s answered %d %s %r" % (tag, what, st, ctype, body[:200]))
    return False


def make_seed(tmp):
    """A data folder with one finished job and one left running (worker never started)."""
    seed = os.path.join(tmp, "seed")
    os.makedirs(seed)
    d = Daemon(seed)
    ids = []
    for _ in range(2):
        st, _, b = d.req("POST", "/v1/jobs", QUICK)
        if st != 202:
            raise SystemExit("seed: submission answered %d" % st)
        ids.append(json.loads(b)["id"])
    for i in ids:
        wait_terminal(d, [i], 60)
    if d.stop() != 0:
        raise SystemExit("seed: velumd did not stop cleanly")
    db = sqlite3.connect(os.path.join(seed, "velum.db"))
    db.execute("UPDATE jobs SET state='running', finished_ms=NULL, failure_kind=NULL, "
               "summary_json=NULL, worker_pid=NULL WHERE id=?", (ids[1],))
    db.commit()
    db.close()
    os.unlink(seed + ".log")
    return seed, ids


def wait_terminal(d, ids, limit):
    """Polls until every job of ids is finished, a read fails, or limit seconds pass; once the
    log shows a database error (the fault fired: a job may now never be recorded as finished),
    for at most one more second."""
    t0 = time.time()
    while time.time() - t0 < limit:
        done = 0
        for i in ids:
            st, _, b = d.req("GET", "/v1/jobs/" + i)
            if st != 200:
                return
            done += json.loads(b)["state"] in TERMINAL
        if done == len(ids):
            return
        if "event=db_error" in open(d.logpath, errors="replace").read():
            limit = min(limit, time.time() - t0 + 1.0)
        time.sleep(0.1)


def wait_fired(d, limit):
    """Waits until the log shows a database error (the armed call came and failed) or velumd
    has exited, for at most limit seconds: the webhook thread's polls reach any k of the normal
    run's count within a few seconds."""
    t0 = time.time()
    while time.time() - t0 < limit and d.p.poll() is None:
        if "event=db_error" in open(d.logpath, errors="replace").read():
            return
        time.sleep(0.05)


def scenario(run_dir, seed_ids, env, valgrind, tag, fails):
    """One run of velumd on a copy of the seed. Returns (exit status, ids answered 202)."""
    d = Daemon(run_dir, env, valgrind)
    accepted = []
    if d.port is None:
        return d.stop(), accepted
    try:
        for n in range(2):
            st, ct, b = d.req("POST", "/v1/jobs", QUICK)
            if answer_ok(tag, "submission %d" % n, st, ct, b, 202, fails):
                accepted.append(json.loads(b)["id"])
        st, ct, b = d.req("GET", "/v1/jobs/" + seed_ids[0])
        answer_ok(tag, "job read", st, ct, b, 200, fails)
        wait_terminal(d, accepted + [seed_ids[1]], 60 if valgrind else 20)
        if "VELUM_FAULT" in env:
            wait_fired(d, 60 if valgrind else 20)
    except (OSError, http.client.HTTPException) as e:
        fails.append("%s: the connection failed (%s): did velumd crash?" % (tag, e))
    return d.stop(), accepted


def verify(run_dir, seed_ids, accepted, tag, fails):
    """Integrity of the database, then every job that must be there, through a clean velumd."""
    db = sqlite3.connect(os.path.join(run_dir, "velum.db"))
    ok = db.execute("PRAGMA integrity_check").fetchone()[0]
    db.close()
    if ok != "ok":
        fails.append("%s: integrity_check: %s" % (tag, ok))
    d = Daemon(run_dir)
    if d.port is None:
        fails.append("%s: velumd does not start after the faulty run: %s"
                     % (tag, open(d.logpath).read()[-400:]))
        d.stop()
        return
    for i in seed_ids + accepted:
        st = d.req("GET", "/v1/jobs/" + i)[0]
        if st != 200:
            fails.append("%s: job %s (%s) answered %d after the restart"
                         % (tag, i, "seed" if i in seed_ids else "202", st))
        elif i in accepted and d.req("GET", "/v1/jobs/%s/files/spec.json" % i)[2] != QUICK:
            fails.append("%s: job %s does not serve its spec.json" % (tag, i))
    if d.stop() != 0:
        fails.append("%s: the clean velumd after the faulty run did not stop cleanly" % tag)


def check_exit(tag, rc, log, fired, fails):
    if rc == 99:
        fails.append("%s: valgrind: %s" % (tag, log[-1500:]))
    elif SAN and rc == 23:
        fails.append("%s: LeakSanitizer: %s" % (tag, log[-1500:]))
    elif rc is None:
        fails.append("%s: velumd did not stop after SIGTERM" % tag)
    elif rc == 1:
        if "event=startup_failed" not in log:
            fails.append("%s: exit 1 without a startup_failed line" % tag)
    elif rc != 0:
        fails.append("%s: velumd exited %d: %s" % (tag, rc, log[-600:]))
    if fired:
        lines = [l for l in log.splitlines() if "event=db_error" in l]
        if not any('trace="srv_sql_' in l and " <- " in l for l in lines):
            fails.append("%s: no db_error line with its trace in the log: %r"
                         % (tag, lines[:2] or log[-400:]))


def main():
    for tool in (VELUMD, SOLVE):
        if not os.access(tool, os.X_OK):
            print("FAIL %s is not built (run make)" % tool)
            return 1
    have_vg = shutil.which("valgrind") is not None and not SAN
    if not have_vg and not SAN:
        print("FAIL valgrind is not installed (config/packages/test.txt)")
        return 1
    fails, runs, vg_runs = [], 0, 0
    tmp = tempfile.mkdtemp(prefix="velum-fq-")
    try:
        seed, seed_ids = make_seed(tmp)
        ref = os.path.join(tmp, "ref")
        shutil.copytree(seed, ref)
        counts_path = os.path.join(tmp, "ref-counts")
        rc, acc = scenario(ref, seed_ids, {"VELUM_FAULT_COUNTS": counts_path}, False, "ref", fails)
        if rc != 0 or len(acc) != 2:
            fails.append("the normal run: exit %s, %d of 2 submissions accepted" % (rc, len(acc)))
        counts = read_counts(counts_path)
        print("calls per site in a normal run: %s"
              % " ".join("%s=%d" % (s, counts.get(s, 0)) for s in SITES))
        for site, n, ks in walk(SITES, counts, fails):
            fired = 0
            for k in ks:
                tag = "%s:%d" % (site, k)
                run_dir = os.path.join(tmp, "run")
                shutil.rmtree(run_dir, ignore_errors=True)
                if os.path.exists(run_dir + ".log"):
                    os.unlink(run_dir + ".log")
                shutil.copytree(seed, run_dir)
                cpath = os.path.join(tmp, "counts")
                if os.path.exists(cpath):
                    os.unlink(cpath)
                vg = have_vg and (VALGRIND_ALL or k in (1, n))
                env = {"VELUM_FAULT": tag, "VELUM_FAULT_COUNTS": cpath}
                rc, acc = scenario(run_dir, seed_ids, env, vg, tag, fails)
                runs += 1
                vg_runs += vg
                hit = read_counts(cpath).get(site, 0) >= k
                fired += hit
                log = open(run_dir + ".log", errors="replace").read()
                check_exit(tag, rc, log, hit, fails)
                verify(run_dir, seed_ids, acc, tag, fails)
            print("%s: %d runs, the fault fired in %d" % (site, len(ks), fired))
            if fired != len(ks):
                fails.append("%s: the fault fired in only %d of %d runs (a k of the normal "
                             "run's count never came)" % (site, fired, len(ks)))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return finish(fails, runs, "%d faulty runs (%d under %s): clean errors with traces, no lost "
                  "job, integrity ok, no leak" % (runs, vg_runs if not SAN else runs,
                                                  "LeakSanitizer" if SAN else "valgrind"))


if __name__ == "__main__":
    sys.exit(main())
