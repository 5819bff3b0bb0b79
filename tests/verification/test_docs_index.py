#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""docs/index.md links every page of docs/, and every link in it resolves (issue 9).

Every docs/*.md and docs/dev/*.md other than the index itself must be linked from docs/index.md
with a relative Markdown link, and every relative link of the index (and of quickstart.md,
examples.md and physics.md, the pages written from it) must name a file that exists, so a
page added, renamed or deleted cannot leave the index behind. Exit 0 pass, 1 fail.
"""
import glob
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DOCS = os.path.join(ROOT, "docs")
FAILS = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        FAILS.append(what)


def links(path):
    text = open(path, encoding="utf-8").read()
    # [text](target) and ![alt](target), relative targets only, anchors dropped
    out = []
    for t in re.findall(r"\]\(([^)\s]+)\)", text):
        if re.match(r"^[a-z]+:", t) or t.startswith("#"):
            continue
        out.append(t.split("#")[0])
    return out


def main():
    index = os.path.join(DOCS, "index.md")
    if not os.path.exists(index):
        check(False, "docs/index.md exists")
        return 1
    linked = set(os.path.normpath(os.path.join(DOCS, t)) for t in links(index))
    pages = sorted(glob.glob(os.path.join(DOCS, "*.md")) + glob.glob(os.path.join(DOCS, "dev", "*.md")))
    for p in pages:
        if os.path.basename(p) == "index.md":
            continue
        check(os.path.normpath(p) in linked, "docs/index.md links %s" % os.path.relpath(p, DOCS))
    for page in ("index.md", "quickstart.md", "examples.md", "physics.md"):
        path = os.path.join(DOCS, page)
        if not os.path.exists(path):
            check(False, "docs/%s exists" % page)
            continue
        for t in links(path):
            target = os.path.normpath(os.path.join(DOCS, t))
            check(os.path.exists(target), "docs/%s: link %s resolves" % (page, t))
    if FAILS:
        print("%d check(s) failed" % len(FAILS))
        return 1
    print("all checks passed (%d pages)" % len(pages))
    return 0


if __name__ == "__main__":
    sys.exit(main())
