#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""prism_log.py OPENAPI LOG...: the violations in the logs of Prism's validating proxy
(tests/api/test_openapi_proxy.sh), and which operations of the document they exercised.

Prism logs each request ("Request received"), the daemon's status ("The upstream call to P has
returned N") and then every violation of that exchange ("Violation: request.body ...",
"Violation: response.headers ..."). Counted, and failing the run:
- every violation of a response: the daemon answered something the document does not allow;
- a violation of a request that the daemon answered with a 2xx or 3xx: the document says the
  request is wrong, the daemon took it (the document is too strict or the daemon too lax);
- an exchange Prism could not complete ("Request terminated with error").
A request violation that the daemon refused (4xx) is what that test sends on purpose (a bad
spec, a bad parameter, an unknown path): the document and the daemon agree that it is wrong.
Prints a summary and each counted violation; exit 1 when there are any."""
import json
import re
import sys

ANSI = re.compile(r"\x1b\[[0-9;]*m")
RECEIVED = re.compile(r"\[HTTP SERVER\] (\w+) (\S+) .*Request received")
RETURNED = re.compile(r"The upstream call to (\S+) has returned (\d+)")
VIOLATION = re.compile(r"\[VALIDATOR\] .*Violation: (\S+) ?(.*)$")
TERMINATED = re.compile(r"\[HTTP SERVER\] (\w+) (\S+) .*Request terminated with error: (.*)$")
METHODS = ("get", "put", "post", "delete", "options", "head", "patch", "trace")


def templates(doc_path):
    with open(doc_path, encoding="utf-8") as f:
        doc = json.load(f)
    out = []
    for path, item in doc["paths"].items():
        rx = re.compile("^" + re.sub(r"\\\{[^}]+\\\}", "[^/]+", re.escape(path)) + "$")
        for m in item:
            if m in METHODS:
                out.append((rx, m, path))
    return out


def operation(tmpls, method, path):
    for rx, m, p in tmpls:
        if m == method and rx.match(path):
            return f"{m.upper()} {p}"
    return None


def scan(lines, tmpls, res):
    cur = None  # [method, path, status]
    for raw in lines:
        line = ANSI.sub("", raw.rstrip("\n"))
        if m := RECEIVED.search(line):
            cur = [m.group(1), m.group(2).split("?")[0], None]
            res["requests"] += 1
            op = operation(tmpls, cur[0], cur[1])
            if op:
                res["operations"][op] = res["operations"].get(op, 0) + 1
        elif (m := RETURNED.search(line)) and cur is not None:
            cur[2] = int(m.group(2))
        elif m := VIOLATION.search(line):
            where, what = m.group(1), m.group(2)
            status = cur[2] if cur else None
            ctx = f"{cur[0].upper()} {cur[1]} -> {status}" if cur else "?"
            if where.startswith("request") and status is not None and 400 <= status < 500:
                res["refused"] += 1
            else:
                res["counted"].append(f"{ctx}: {where} {what}")
        elif m := TERMINATED.search(line):
            res["counted"].append(f"{m.group(1).upper()} {m.group(2)}: Prism could not complete "
                                  f"the exchange: {m.group(3)}")


def main(argv):
    tmpls = templates(argv[1])
    res = {"requests": 0, "refused": 0, "counted": [], "operations": {}}
    for log in argv[2:]:
        with open(log, encoding="utf-8", errors="replace") as f:
            scan(f, tmpls, res)
    all_ops = sorted({f"{m.upper()} {p}" for _, m, p in tmpls})
    missed = [op for op in all_ops if op not in res["operations"]]
    print(f"prism: {res['requests']} requests checked, {len(res['operations'])} of "
          f"{len(all_ops)} operations exercised, {res['refused']} request violations refused "
          f"by the daemon (4xx, on purpose), {len(res['counted'])} violations counted")
    if missed:
        print("operations not exercised through the proxy: " + ", ".join(missed))
    for v in res["counted"]:
        print("VIOLATION " + v)
    return 1 if res["counted"] else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
