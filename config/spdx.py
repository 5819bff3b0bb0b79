#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""spdx.py: lists (--check) or adds (--fix) the SPDX line of every committed source file.

A source file is one whose name matches SOURCE_PATTERNS; the line must stand in its first
three lines (after a shebang). tests/specs/test_spdx.sh runs --check; `make spdx` runs --fix."""
import fnmatch
import os
import subprocess
import sys

TAG = "SPDX-License-Identifier: MIT"
SOURCE_PATTERNS = ["*.c", "*.h", "*.sh", "*.py", "*.js", "*.mjs", "*.css", "*.html", "*.geo",
                   "Makefile", ".ci/run", "config/*.conf", "config/*.service", "docs/man/*.[0-9]",
                   "*.dict"]
SKIP = ["tests/fuzz/corpus/*"]


def comment_line(path):
    if path.endswith((".c", ".h", ".js", ".mjs", ".css", ".geo")):
        return "/* " + TAG + " */"
    if path.endswith(".html"):
        return "<!-- " + TAG + " -->"
    if fnmatch.fnmatch(path, "docs/man/*"):
        return '.\\" ' + TAG
    return "# " + TAG


def listed_files():
    """The committed files; in an unpacked release tarball (no .git), every file but build trees."""
    if os.path.isdir(".git") or os.path.isfile(".git"):
        out = subprocess.run(["git", "ls-files"], capture_output=True, text=True, check=True)
        return out.stdout.splitlines()
    files = []
    for top, dirs, names in os.walk("."):
        dirs[:] = [d for d in dirs if d != ".git" and not d.startswith(("build", "node_modules"))]
        files += [os.path.relpath(os.path.join(top, n)) for n in names]
    return sorted(files)


def sources():
    for p in listed_files():
        if any(fnmatch.fnmatch(p, s) for s in SKIP):
            continue
        name = p.rsplit("/", 1)[-1]
        if any(fnmatch.fnmatch(p, pat) or fnmatch.fnmatch(name, pat) for pat in SOURCE_PATTERNS):
            yield p


def has_tag(path):
    with open(path, encoding="utf-8", errors="replace") as f:
        head = [f.readline() for _ in range(3)]
    return any(TAG in line for line in head)


def add_tag(path):
    with open(path, encoding="utf-8") as f:
        text = f.read()
    line = comment_line(path) + "\n"
    if text.startswith("#!") or text.startswith("<!DOCTYPE"):
        first, _, rest = text.partition("\n")
        text = first + "\n" + line + rest
    else:
        text = line + text
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)


def main():
    fix = "--fix" in sys.argv
    missing = [p for p in sources() if not has_tag(p)]
    for p in missing:
        if fix:
            add_tag(p)
        print(("added: " if fix else "no SPDX line: ") + p)
    if not fix and missing:
        print(f"{len(missing)} source files lack '{TAG}' in their first three lines")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
