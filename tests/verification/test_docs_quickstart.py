#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""The commands of docs/quickstart.md use only what exists (issue 9).

A new user copies the quick start's command blocks as they are. This test reads every ```sh
block of docs/quickstart.md and checks:

- every curl request (method from -X, -I/--head, or POST when it sends --data; path from its
  $V/... or http://127.0.0.1:8080/... URL, ids such as $ID or a literal 26-character job id
  taken as {id}) is an endpoint that docs/api.md documents under a "### METHOD /path" heading
  (GET|HEAD, and "/result, /report, /log" style lists are expanded), and a files/NAME request
  names a file that docs/api.md lists;
- every curl request that sends a file (--data-binary @FILE, --data @FILE) names a file that
  exists in the repository;
- every `make TARGET` is a target of the Makefile, and every build/bin/PROGRAM is a program the
  Makefile builds;
- every other repository path the blocks mention (config/..., docs/..., tests/...) exists.

Exit 0 pass, 1 fail.
"""
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
QS = os.path.join(ROOT, "docs", "quickstart.md")
API = os.path.join(ROOT, "docs", "api.md")
FAILS = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        FAILS.append(what)
    return cond


def sh_blocks(text):
    """The ```sh blocks, with backslash continuations joined."""
    out = []
    for m in re.finditer(r"^```sh\s*\n(.*?)^```", text, flags=re.M | re.S):
        out.append(re.sub(r"\\\n\s*", " ", m.group(1)))
    return out


def api_endpoints(text):
    """{(METHOD, path pattern)} from the '### METHOD /path' headings of docs/api.md."""
    eps = set()
    for m in re.finditer(r"^### +([A-Z|]+) +(/\S+)(.*)$", text, flags=re.M):
        methods = m.group(1).split("|")
        first = m.group(2).rstrip(",")
        paths = [first]
        # "GET /v1/jobs/{id}/result, /report, /log": siblings of the last segment
        for extra in re.findall(r",\s*(/[A-Za-z0-9_{}.-]+)", m.group(2) + m.group(3)):
            paths.append(first.rsplit("/", 1)[0] + extra)
        for p in paths:
            for meth in methods:
                eps.add((meth, p))
    return eps


def api_files(text):
    """The file names docs/api.md lists for /files/{name}."""
    m = re.search(r"files that exist now, among(.*?)\.\s", text, flags=re.S)
    return set(re.findall(r"`([A-Za-z0-9_.-]+\.[a-z0-9]+)`", m.group(1))) if m else set()


def matches(path, pattern):
    rx = "^" + re.sub(r"\\\{[a-z_]+\\\}", "[^/]+", re.escape(pattern)) + "$"
    return re.match(rx, path) is not None


def curl_requests(block):
    """(method, path, data files, text) for each curl invocation of the daemon in a block."""
    reqs = []
    for line in block.splitlines():
        segs = re.split(r"(?=\bcurl\s)", line)
        for seg in segs:
            if not seg.startswith("curl"):
                continue
            seg = re.split(r"\s\|\s|\)\s*(?:$|[;&|])|;\s", seg)[0]
            url = re.search(r"(?:\$V|\$\{V\}|https?://127\.0\.0\.1:8080)(/[^\s'\")]*)", seg)
            if url is None:
                continue
            path = url.group(1).split("?")[0]
            path = re.sub(r"\$\{?[A-Z_]+\}?", "{id}", path)
            path = re.sub(r"/[a-z2-7]{26}(?=/|$)", "/{id}", path)
            m = re.search(r"\s-X\s*([A-Z]+)", seg)
            if m:
                method = m.group(1)
            elif re.search(r"\s(-I|--head)\b", seg) or re.search(r"\s-[a-zA-Z]*I[a-zA-Z]*\s", seg):
                method = "HEAD"
            elif re.search(r"\s(--data\S*|-d)\s", seg):
                method = "POST"
            else:
                method = "GET"
            data = re.findall(r"--data(?:-binary)?\s+@(\S+)", seg)
            reqs.append((method, path, data, seg.strip()))
    return reqs


def makefile_targets():
    mk = open(os.path.join(ROOT, "Makefile"), encoding="utf-8").read()
    targets = set(re.findall(r"^([A-Za-z][A-Za-z0-9_-]*):", mk, flags=re.M))
    phony = re.search(r"^\.PHONY:(.*)$", mk, flags=re.M)
    if phony:
        targets |= set(phony.group(1).split())
    progs = set(re.findall(r"\$\(BUILD\)/bin/([A-Za-z0-9_-]+)", mk))
    return targets, progs


def main():
    for p in (QS, API):
        if not check(os.path.exists(p), "%s exists" % os.path.relpath(p, ROOT)):
            return 1
    qs = open(QS, encoding="utf-8").read()
    api = open(API, encoding="utf-8").read()
    eps = api_endpoints(api)
    files = api_files(api)
    check(len(eps) >= 10, "docs/api.md documents %d endpoints under ### headings" % len(eps))
    check("result.h5" in files and "preview.svg" in files,
          "docs/api.md lists the job files (%s)" % ", ".join(sorted(files)))
    blocks = sh_blocks(qs)
    check(len(blocks) >= 5, "docs/quickstart.md has %d sh blocks" % len(blocks))
    targets, progs = makefile_targets()
    n_req = 0
    for b in blocks:
        for method, path, data, seg in curl_requests(b):
            n_req += 1
            known = [(m, p) for (m, p) in eps if m == method and matches(path, p)]
            check(len(known) > 0, "%s %s is documented in docs/api.md  [%s]" % (method, path, seg[:90]))
            fm = re.match(r"^/v1/jobs/\{id\}/files/([^/]+)$", path)
            if fm:
                check(fm.group(1) in files, "files/%s is a job file docs/api.md lists" % fm.group(1))
            for d in data:
                check(os.path.exists(os.path.join(ROOT, d)), "request body file %s exists" % d)
        for t in re.findall(r"(?:^|[\s;&(])make\s+([a-z][a-z0-9_-]*)", b, flags=re.M):
            check(t in targets, "make %s is a Makefile target" % t)
        for prog in re.findall(r"\bbuild/bin/([A-Za-z0-9_-]+)", b):
            check(prog in progs, "build/bin/%s is built by the Makefile" % prog)
        for ref in re.findall(r"\b((?:config|docs|tests)/[A-Za-z0-9_./-]+[A-Za-z0-9_])", b):
            check(os.path.exists(os.path.join(ROOT, ref)), "%s exists" % ref)
    check(n_req >= 8, "the quick start makes %d curl requests of the daemon" % n_req)
    if FAILS:
        print("%d check(s) failed" % len(FAILS))
        return 1
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
