# SPDX-License-Identifier: MIT
"""test_fault_service.py: the daemon under faults of its clients, its database and itself
(issue 8). Each part starts the real velumd on a free loopback port with a temporary data folder.

1. Burst: 2000 submissions from 16 client threads against max_queued = 40. Every answer is a
   202 or a clean 503 (problem+json type queue-full, Retry-After); no other status, no reset;
   every id that got a 202 is listed by GET /v1/jobs; the database passes integrity_check.
2. kill -9 of velumd during a burst of submissions from wrk at 64 connections (the rate of
   bench/service.sh), three times on one data folder; wrk's Lua script records the id of every
   202: each is there after the restart (listed, GET 200, its spec in its committed row, byte
   for byte, and served as files/spec.json); jobs lost must be 0.
3. 500 slow or idle connections (half send an unfinished header and trickle bytes, half send
   nothing) from ten other loopback addresses (the per-address limit is 256): GET /health from
   127.0.0.1 keeps being answered within its 5 s client timeout, and the silent ones are closed
   by the daemon after its connection timeout (connection_timeout = 3 s here), freeing their slots.
4. SQLite busy: another process holds the write lock (BEGIN IMMEDIATE). For 2 s from the
   submission: it waits and then gets its 202, answered after the lock was released. For 8 s
   and until it has been answered (past the 5 s busy timeout): a submission gets 503
   database-busy with Retry-After and leaves no job and no job folder; reads (/health, the job
   resource) are answered meanwhile; a job that finishes while the lock is held is recorded as
   succeeded once it is released (not stuck in running).

Timing thresholds are client timeouts, not performance claims (the test machine may be loaded).
"""
import http.client
import json
import os
import shutil
import signal
import socket
import sqlite3
import subprocess
import sys
import tempfile
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("VELUM_BUILD", "build")
if not os.path.isabs(BUILD):
    BUILD = os.path.join(ROOT, BUILD)
VELUMD = os.path.join(BUILD, "bin", "velumd")
SOLVE = os.path.join(BUILD, "bin", "velum-solve")
QUICK = open(os.path.join(ROOT, "tests", "api", "specs", "quick.json"), "rb").read()
MEDIUM = open(os.path.join(ROOT, "tests", "api", "specs", "medium.json"), "rb").read()

fails = 0


def check(what, cond, extra=""):
    global fails
    if cond:
        print("ok   " + what)
    else:
        fails += 1
        print("FAIL " + what + (": " + str(extra) if extra else ""))


class Daemon:
    def __init__(self, data, *flags):
        self.data = data
        os.makedirs(data, exist_ok=True)
        addr = os.path.join(data, "velumd.addr")
        if os.path.exists(addr):
            os.unlink(addr)
        self.log = open(data + ".log", "ab")
        self.p = subprocess.Popen([VELUMD, "--data", data, "--listen", "127.0.0.1:0", "--solver",
                                   SOLVE] + list(flags), stdout=self.log, stderr=self.log)
        t0 = time.time()
        while not (os.path.exists(addr) and os.path.getsize(addr) > 0):
            if self.p.poll() is not None or time.time() - t0 > 15:
                raise SystemExit("velumd did not start: " + open(data + ".log").read()[-2000:])
            time.sleep(0.05)
        host, port = open(addr).read().strip().rsplit(":", 1)
        self.host, self.port = host, int(port)

    def conn(self, timeout=30, source=None):
        return http.client.HTTPConnection(self.host, self.port, timeout=timeout,
                                          source_address=(source, 0) if source else None)

    def req(self, method, path, body=None, headers=None, timeout=30):
        c = self.conn(timeout)
        try:
            c.request(method, path, body=body, headers=headers or {})
            r = c.getresponse()
            return r.status, dict(r.getheaders()), r.read()
        finally:
            c.close()

    def submit(self, c, spec=QUICK):
        c.request("POST", "/v1/jobs", body=spec, headers={"Content-Type": "application/json"})
        r = c.getresponse()
        return r.status, dict(r.getheaders()), r.read()

    def list_ids(self):
        ids, tok = set(), ""
        while True:
            st, _, b = self.req("GET", "/v1/jobs?limit=500" + ("&page_token=" + tok if tok else ""))
            d = json.loads(b)
            ids.update(j["id"] for j in d["jobs"])
            tok = d["next_page_token"]
            if not tok:
                return ids

    def kill9(self):
        self.p.send_signal(signal.SIGKILL)
        self.p.wait()

    def stop(self):
        if self.p.poll() is None:
            self.p.send_signal(signal.SIGTERM)
            try:
                self.p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.kill9()
        self.log.close()


def stray_workers_kill():
    """Workers of daemons killed here run in their own process groups: kill them by pid."""
    out = subprocess.run(["pgrep", "-f", "velum-solve .*" + TMP], capture_output=True, text=True)
    for pid in out.stdout.split():
        try:
            os.kill(int(pid), signal.SIGKILL)
        except (ProcessLookupError, ValueError):
            pass


def burst(d, n, threads, on_answer=None, stop_evt=None):
    """n submissions over `threads` keep-alive connections; returns a list of (status, headers,
    body or exception) in completion order."""
    out, lock = [], threading.Lock()
    left = [n]

    def worker():
        c = d.conn(60)
        while True:
            with lock:
                if left[0] == 0 or (stop_evt is not None and stop_evt.is_set()):
                    break
                left[0] -= 1
            try:
                a = d.submit(c)
            except Exception as e:  # reset or closed: the daemon died under us (part 2)
                a = (None, {}, e)
                c.close()
                c = d.conn(60)
            with lock:
                out.append(a)
                if on_answer is not None:
                    on_answer(len(out))
        c.close()

    ts = [threading.Thread(target=worker) for _ in range(threads)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    return out


def part_burst():
    print("# 1. 2000 submissions against max_queued = 40")
    d = Daemon(os.path.join(TMP, "burst"), "--workers", "1", "--max-queued", "40")
    t0 = time.time()
    ans = burst(d, 2000, 16)
    dt = time.time() - t0
    codes = {}
    for st, h, b in ans:
        codes[st] = codes.get(st, 0) + 1
    print("   %d answers in %.1f s: %s" % (len(ans), dt, codes))
    check("2000 answers", len(ans) == 2000)
    check("only 202 and 503", set(codes) <= {202, 503}, codes)
    check("some 503 (the limit was reached)", codes.get(503, 0) > 0, codes)
    bad503 = [a for a in ans if a[0] == 503 and not (
        a[1].get("Retry-After", "").isdigit() and
        a[1].get("Content-Type") == "application/problem+json" and
        json.loads(a[2]).get("type", "").endswith("queue-full"))]
    check("every 503 is queue-full problem+json with Retry-After", not bad503, bad503[:1])
    ids = [json.loads(b)["id"] for st, h, b in ans if st == 202]
    check("202 ids are distinct", len(set(ids)) == len(ids))
    listed = d.list_ids()
    missing = set(ids) - listed
    check("every 202 id is in GET /v1/jobs (%d accepted)" % len(ids), not missing,
          "%d missing" % len(missing))
    check("no job that was refused exists", len(listed) == len(ids), (len(listed), len(ids)))
    folders = set(os.listdir(os.path.join(d.data, "jobs")))
    # a folder is made when a worker claims its job: none for a refused submission
    check("job folders only for accepted jobs", folders <= set(ids),
          (len(folders - set(ids)), len(ids)))
    d.stop()
    db = sqlite3.connect(os.path.join(d.data, "velum.db"))
    check("integrity_check ok", db.execute("PRAGMA integrity_check").fetchone()[0] == "ok")
    db.close()
    return len(ans), codes


WRK_LUA = r"""
-- each wrk thread appends the id of every 202 it got to its own file
local n = 0
function setup(thread)
    n = n + 1
    thread:set("tid", n)
end
function init(args)
    ids = io.open(args[1] .. "." .. tid, "w")
    local f = io.open(args[2], "r")
    wrk.body = f:read("*a")
    f:close()
    wrk.method = "POST"
    wrk.headers["Content-Type"] = "application/json"
end
function response(status, headers, body)
    if status == 202 then
        local id = body:match('"id"%s*:%s*"([a-z0-9]+)"')
        if id then ids:write(id, "\n") end
    end
end
"""


def spec_lost(d, data, ids):
    """The ids among ids whose committed row does not hold the submitted spec byte for byte
    (a submission makes no job folder: the row is the spec's durable copy), plus those of a
    sample whose files/spec.json is not that spec."""
    db = sqlite3.connect("file:%s?mode=ro" % os.path.join(data, "velum.db"), uri=True,
                         timeout=30)
    try:
        rows = dict(db.execute("SELECT id, spec_json FROM jobs").fetchall())
    finally:
        db.close()
    want = QUICK.decode()
    bad = [i for i in ids if rows.get(i) != want]
    for i in ids[:10] + ids[-10:]:
        if d.req("GET", "/v1/jobs/%s/files/spec.json" % i)[2] != QUICK:
            bad.append(i + " (files/spec.json)")
    return bad


def part_kill9():
    print("# 2. kill -9 of velumd during a burst at 64 connections (wrk), three times")
    data = os.path.join(TMP, "kill9")
    lua = os.path.join(TMP, "ids.lua")
    with open(lua, "w") as f:
        f.write(WRK_LUA)
    lost_total, accepted_total = 0, 0
    for rnd in range(3):
        d = Daemon(data, "--workers", "1", "--max-queued", "10000000")
        before = d.list_ids()
        ids_base = os.path.join(TMP, "ids-%d" % rnd)
        # the burst runs 4 s; velumd is killed 1.5 + 0.5 * rnd s into it
        w = subprocess.Popen(["wrk", "-t2", "-c64", "-d4s", "-s", lua,
                              "http://%s:%d/v1/jobs" % (d.host, d.port), "--", ids_base,
                              os.path.join(ROOT, "tests", "api", "specs", "quick.json")],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        dt = 1.5 + 0.5 * rnd
        time.sleep(dt)
        d.kill9()
        d.log.close()
        out = w.communicate(timeout=60)[0].decode(errors="replace")
        ids = []
        for t in (1, 2):
            if os.path.exists(ids_base + ".%d" % t):
                ids += open(ids_base + ".%d" % t).read().split()
        d = Daemon(data, "--workers", "1")
        listed = d.list_ids()
        lost = [i for i in ids if i not in listed]
        gone = [i for i in lost[:20] + ids[-20:] if d.req("GET", "/v1/jobs/" + i)[0] != 200]
        nospec = spec_lost(d, data, ids)
        print("   round %d: %d accepted (202) in the %.1f s before the kill, %.0f/s; %d lost"
              % (rnd + 1, len(ids), dt, len(ids) / dt, len(lost)))
        check("round %d: wrk ran (%s)" % (rnd + 1, out.strip().splitlines()[-1][:60]
                                          if out.strip() else "no output"),
              w.returncode == 0 and len(ids) > 0, out[-300:])
        check("round %d: every 202 survives the restart" % (rnd + 1), not lost and not gone,
              (len(lost), len(gone)))
        check("round %d: every 202 has its spec (row and files/spec.json)" % (rnd + 1), not nospec,
              nospec[:5])
        check("round %d: no job from before is gone" % (rnd + 1), before <= listed,
              len(before - listed))
        lost_total += len(lost)
        accepted_total += len(ids)
        d.stop()
        stray_workers_kill()
    db = sqlite3.connect(os.path.join(data, "velum.db"))
    check("integrity_check ok after three kills",
          db.execute("PRAGMA integrity_check").fetchone()[0] == "ok")
    db.close()
    return accepted_total, lost_total


def health(d, timeout=5.0):
    t0 = time.time()
    try:
        st, _, b = d.req("GET", "/health", timeout=timeout)
    except Exception as e:
        return None, time.time() - t0
    return st, time.time() - t0


def part_slow():
    print("# 3. 500 slow or idle connections")
    conf = os.path.join(TMP, "slow.conf")
    with open(conf, "w") as f:
        f.write("connection_timeout = 3\n")
    d = Daemon(os.path.join(TMP, "slow"), "--workers", "1", "--config", conf)
    socks = []
    for i in range(500):
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        s.bind(("127.0.0.%d" % (2 + i % 10), 0))
        s.settimeout(5)
        s.connect((d.host, d.port))
        if i % 2 == 0:
            s.sendall(b"GET /health HTTP/1.1\r\nHost: x\r\nX-Slow: ")  # never finished
        socks.append(s)
    worst, answered = 0.0, 0
    for k in range(20):
        st, dt = health(d)
        answered += st == 200
        worst = max(worst, dt)
        # keep the slow half trickling (one byte each), as a slowloris does
        for s in socks[: 100: 2]:
            try:
                s.send(b"a")
            except OSError:
                pass
    print("   /health with 500 slow or idle connections open: %d/20 answered, slowest %.3f s"
          % (answered, worst))
    check("/health answered every time within 5 s", answered == 20, answered)
    st, _, b = d.req("GET", "/v1/service-info")
    check("service-info answered with the connections open", st == 200)
    # connection_timeout = 3: what stays silent is closed by the daemon, freeing its slot; each
    # is waited for until 3 + 15 s from now (the daemon's timeout, then room for a loaded
    # machine), so only one that stays open that long counts as not closed
    deadline = time.time() + 3 + 15
    closed = 0
    for s in socks[1::2]:
        s.settimeout(max(0.01, deadline - time.time()))
        try:
            closed += s.recv(1) == b""
        except (socket.timeout, OSError) as e:
            closed += not isinstance(e, socket.timeout)
    check("the 250 idle connections were closed after connection_timeout (%d closed)" % closed,
          closed == 250)
    st, dt = health(d)
    check("/health still answered", st == 200)
    for s in socks:
        s.close()
    d.stop()
    return answered, worst


def lock_db(path, seconds, ready, start=None, until=None, times=None):
    """Takes the write lock of the database at path (then sets ready) and holds it for `seconds`
    (counted from when the event start is set, with start), then until the event until is set
    (with until); each wait on an event is at most 60 s. times["released"]: when the lock was
    given up."""
    db = sqlite3.connect(path, isolation_level=None, timeout=10)
    db.execute("BEGIN IMMEDIATE")
    ready.set()
    if start is not None:
        start.wait(60)
    time.sleep(seconds)
    if until is not None:
        until.wait(60)
    if times is not None:
        times["released"] = time.time()
    db.execute("COMMIT")
    db.close()


def part_busy():
    print("# 4. another process holds the database write lock")
    d = Daemon(os.path.join(TMP, "busy"), "--workers", "1")
    dbp = os.path.join(d.data, "velum.db")
    # short lock: held for 2 s from when the submission is sent; it waits, and its answer comes
    # after the lock was released
    ready, sent = threading.Event(), threading.Event()
    times = {}
    t = threading.Thread(target=lock_db, args=(dbp, 2, ready, sent, None, times))
    t.start()
    ready.wait()
    sent.set()
    t0 = time.time()
    st, h, b = d.req("POST", "/v1/jobs", QUICK, {"Content-Type": "application/json"})
    t1 = time.time()
    t.join()
    check("2 s lock: the submission waits and gets 202 (waited %.1f s)" % (t1 - t0),
          st == 202 and t1 >= times["released"], (st, t1 - times["released"]))
    ids = [json.loads(b)["id"]] if st == 202 else []
    # a job running when the long lock starts
    st, h, b = d.req("POST", "/v1/jobs", MEDIUM, {"Content-Type": "application/json"})
    run_id = json.loads(b)["id"]
    ids.append(run_id)
    t0 = time.time()
    while json.loads(d.req("GET", "/v1/jobs/" + run_id)[2])["state"] != "running":
        if time.time() - t0 > 30:
            break
        time.sleep(0.05)
    # long lock: at least 8 s, and held until the submission has been answered and the reads
    # below are done, so that the submission meets the 5 s busy timeout however late it is sent
    ready, answered = threading.Event(), threading.Event()
    t = threading.Thread(target=lock_db, args=(dbp, 8, ready, None, answered))
    t.start()
    ready.wait()
    was = json.loads(d.req("GET", "/v1/jobs/" + run_id)[2])["state"]
    check("a job was running when the lock was taken", was == "running", was)
    t0 = time.time()
    st, h, b = d.req("POST", "/v1/jobs", QUICK, {"Content-Type": "application/json"}, timeout=30)
    dt = time.time() - t0
    ok503 = st == 503 and h.get("Retry-After", "").isdigit() and \
        json.loads(b).get("type", "").endswith("database-busy")
    check("8 s lock: submission answered 503 database-busy with Retry-After (after %.1f s)" % dt,
          ok503, (st, b[:200]))
    hs, hdt = health(d)
    js = d.req("GET", "/v1/jobs/" + run_id, timeout=5)[0]
    check("reads answered during the lock (/health %s in %.2f s, job %s)" % (hs, hdt, js),
          hs == 200 and js == 200)
    answered.set()
    t.join()
    t0 = time.time()
    state = None
    while time.time() - t0 < 60:
        state = json.loads(d.req("GET", "/v1/jobs/" + run_id)[2])["state"]
        if state in ("succeeded", "failed"):
            break
        time.sleep(0.1)
    check("the job that finished under the lock is recorded: %s" % state, state == "succeeded")
    st, h, b = d.req("POST", "/v1/jobs", QUICK, {"Content-Type": "application/json"})
    check("after the lock: submission 202", st == 202)
    if st == 202:
        ids.append(json.loads(b)["id"])
    listed = d.list_ids()
    check("exactly the accepted jobs exist", listed == set(ids), (len(listed), len(ids)))
    folders = set(os.listdir(os.path.join(d.data, "jobs")))
    check("no job folder left by the refused submission", folders <= set(ids), folders - set(ids))
    d.stop()
    out = open(d.data + ".log").read()
    check("the daemon logged the busy database", "event=db_busy" in out)


def main():
    global TMP
    for tool in (VELUMD, SOLVE):
        if not os.access(tool, os.X_OK):
            print("%s is not built (run make)" % tool)
            return 1
    if shutil.which("wrk") is None:
        print("wrk is not installed (config/packages/test.txt)")
        return 1
    TMP = tempfile.mkdtemp(prefix="velum-fault.")
    try:
        n, codes = part_burst()
        acc, lost = part_kill9()
        answered, worst = part_slow()
        part_busy()
        print("summary: burst %d -> %s; kill -9 x3: %d accepted, %d lost; slow: %d/20 health, "
              "slowest %.3f s" % (n, codes, acc, lost, answered, worst))
    finally:
        stray_workers_kill()
        shutil.rmtree(TMP, ignore_errors=True)
    print("all checks passed" if fails == 0 else "%d check(s) failed" % fails)
    return 0 if fails == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
