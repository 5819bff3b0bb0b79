#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""docs/examples.md documents every example spec, and only those (issue 9).

For every config/examples/NAME.json there must be a section "## NAME.json" in docs/examples.md
that names the file (`config/examples/NAME.json`), says its model (the spec's "model":
membrane or peridynamic) and shows its preview, ![...](img/examples/NAME.png), a PNG that exists
under docs/img/examples/ (a real PNG: signature and IHDR, at least 100 x 100 pixels). Every
section, spec path and example image the page names must in turn exist, so a deleted or renamed
example cannot leave a stale entry behind. A spec that does not parse as JSON fails too.

Regenerate the pictures with `sh docs/img/render.sh` (or `sh docs/img/render.sh NAME`).
Exit 0 pass, 1 fail.
"""
import glob
import json
import os
import re
import struct
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DOC = os.path.join(ROOT, "docs", "examples.md")
FAILS = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        FAILS.append(what)
    return cond


def png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    if len(head) < 24 or head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        return None
    return struct.unpack(">II", head[16:24])


def sections(text):
    """{heading: body} for the level-2 headings."""
    out = {}
    parts = re.split(r"^## +(.+?)\s*$", text, flags=re.M)
    for i in range(1, len(parts), 2):
        out[parts[i].strip().strip("`")] = parts[i + 1]
    return out


def main():
    if not check(os.path.exists(DOC), "docs/examples.md exists"):
        return 1
    text = open(DOC, encoding="utf-8").read()
    secs = sections(text)
    specs = sorted(glob.glob(os.path.join(ROOT, "config", "examples", "*.json")))
    check(len(specs) > 0, "config/examples has specs")
    names = []
    for path in specs:
        base = os.path.basename(path)
        name = base[:-5]
        names.append(base)
        try:
            spec = json.load(open(path, encoding="utf-8"))
        except ValueError as e:
            check(False, "%s parses as JSON (%s)" % (base, e))
            continue
        body = secs.get(base)
        if not check(body is not None, "%s has a section '## %s' in docs/examples.md" % (base, base)):
            continue
        check("config/examples/%s" % base in body, "%s: the section names config/examples/%s" % (base, base))
        model = spec.get("model", "")
        check(re.search(r"\b%s\b" % re.escape(model), body) is not None,
              "%s: the section says its model (%s)" % (base, model))
        img = "img/examples/%s.png" % name
        check(re.search(r"!\[[^\]]*\]\(%s\)" % re.escape(img), body) is not None,
              "%s: the section shows its preview ![...](%s)" % (base, img))
        size = png_size(os.path.join(ROOT, "docs", img)) if os.path.exists(os.path.join(ROOT, "docs", img)) else None
        check(size is not None and size[0] >= 100 and size[1] >= 100,
              "%s: docs/%s is a PNG of at least 100 x 100 (%s)" % (base, img, size))
    # and the other way round: nothing documented that does not exist
    for head in secs:
        if head.endswith(".json"):
            check(head in names, "section '## %s' is an example in config/examples/" % head)
    for ref in sorted(set(re.findall(r"config/examples/([A-Za-z0-9_.-]+\.json)", text))):
        check(ref in names, "docs/examples.md names config/examples/%s, which exists" % ref)
    for ref in sorted(set(re.findall(r"\]\((img/[^)\s]+)\)", text))):
        check(os.path.exists(os.path.join(ROOT, "docs", ref)), "image docs/%s exists" % ref)
    for png in sorted(glob.glob(os.path.join(ROOT, "docs", "img", "examples", "*.png"))):
        base = os.path.basename(png)[:-4] + ".json"
        check(base in names, "docs/img/examples/%s belongs to an example" % os.path.basename(png))
    if FAILS:
        print("%d check(s) failed" % len(FAILS))
        return 1
    print("all checks passed (%d examples)" % len(names))
    return 0


if __name__ == "__main__":
    sys.exit(main())
