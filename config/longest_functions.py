#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""longest_functions.py [--min N] [--top K] [PATH ...]: the C functions longer than N lines
(default 120, the code habits' limit) in each PATH, a file or a folder (default solver/ and
server/), longest first (--top K: the K longest, whatever their length), as
"lines  file:line  name". The length counts from the first line of the definition (its return
type) to the closing brace.

Functions are found by brace depth with comments, strings and character literals skipped: a
block opened at depth 0 whose header (the text since the previous top-level ';', '}' or
preprocessor line) ends in ')' and has an identifier before its first '(' is a function; a
struct, union, enum or initializer is not. Preprocessor lines are skipped, so a function whose
braces are split across #if branches would be measured wrongly (none is today)."""
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def strip_code(text):
    """text with comments, string and char literals blanked (newlines kept) and preprocessor
    lines blanked, so braces and line numbers can be read off directly."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if (i == 0 or text[i - 1] == "\n") and text[i:i + 200].lstrip(" \t").startswith("#"):
            # a preprocessor line, with its continuations
            while i < n and not (text[i] == "\n" and text[i - 1] != "\\"):
                out.append("\n" if text[i] == "\n" else " ")
                i += 1
            continue
        if text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
            continue
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
            continue
        if c in "\"'":
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == "\\" else 1
            out.append(c + re.sub(r"[^\n]", " ", text[i + 1:j]) + c)
            i = j + 1
            continue
        out.append(c)
        i += 1
    return "".join(out)


HEADER = re.compile(r"([A-Za-z_]\w*)\s*\(")
MACRO_NAME = re.compile(r"([A-Za-z_]\w*\s*\(\s*\w+\s*\))\s*\(")


def functions(path):
    """(name, first line, last line) of every function defined in path."""
    text = strip_code(open(path, encoding="utf-8", errors="replace").read())
    found, depth, start, name = [], 0, 0, None
    header_from = 0
    for i, c in enumerate(text):
        if c == "{":
            if depth == 0:
                header = text[header_from:i]
                m = HEADER.search(header)
                if m and header.rstrip().endswith(")") and "=" not in header.split("(")[0] \
                        and not re.search(r"\b(struct|union|enum)\s+\w*\s*$", header.rstrip()):
                    mm = MACRO_NAME.search(header)
                    name = mm.group(1).replace(" ", "") if mm and mm.start() == m.start() else m.group(1)
                    lead = len(header) - len(header.lstrip())
                    start = text.count("\n", 0, header_from + lead) + 1
                else:
                    name = None
            depth += 1
        elif c == "}":
            depth -= 1
            if depth == 0:
                if name is not None:
                    found.append((name, start, text.count("\n", 0, i) + 1))
                name = None
                header_from = i + 1
        elif c == ";" and depth == 0:
            header_from = i + 1
    return found


def main(argv):
    limit, top, dirs = 120, 0, []
    args = list(argv)
    while args:
        a = args.pop(0)
        if a == "--min":
            limit = int(args.pop(0))
        elif a == "--top":
            top = int(args.pop(0))
        else:
            dirs.append(a)
    dirs = dirs or [os.path.join(ROOT, "solver"), os.path.join(ROOT, "server")]
    rows = []
    paths = []
    for d in dirs:
        if os.path.isfile(d):
            paths.append(d)
        for dirpath, _, files in os.walk(d):
            paths += [os.path.join(dirpath, f) for f in sorted(files) if f.endswith((".c", ".h"))]
    for p in paths:
        for name, a, b in functions(p):
            rows.append((b - a + 1, os.path.relpath(os.path.abspath(p), ROOT), a, name))
    rows.sort(key=lambda r: (-r[0], r[1], r[2]))
    total = len(rows)
    long_rows = [r for r in rows if r[0] > limit]
    shown = long_rows if not top else rows[:top]
    for n, p, a, name in shown:
        print("%5d  %s:%d  %s" % (n, p, a, name))
    print("%d of %d functions are over %d lines" % (len(long_rows), total, limit))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
