#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""js_json.py FILE: exit 0 when FILE is JSON that a JavaScript JSON.parse + JSON.stringify (what
Prism does to a JSON request body before passing it on) carries without changing its meaning:
strict JSON (no NaN or Infinity), finite numbers, integers within 2^53, no key twice in one
object, and small (under 16 KiB: bigger bodies in tests/api are tests of the size limits, and
re-serializing changes their size). Exit 1 otherwise, with the reason."""
import json
import sys

LIMIT = 16 * 1024


def reject(_):
    raise ValueError("NaN or Infinity")


def pairs(ps):
    keys = [k for k, _ in ps]
    if len(keys) != len(set(keys)):
        raise ValueError("a key twice in one object")
    return dict(ps)


def exact(x):
    if isinstance(x, bool) or x is None or isinstance(x, str):
        return True
    if isinstance(x, int):
        return abs(x) <= 2**53
    if isinstance(x, float):
        return x == x and abs(x) != float("inf")
    if isinstance(x, list):
        return all(exact(v) for v in x)
    return all(exact(v) for v in x.values())


def main(path):
    with open(path, "rb") as f:
        raw = f.read()
    if len(raw) >= LIMIT:
        print("over 16 KiB")
        return 1
    try:
        doc = json.loads(raw.decode("utf-8"), parse_constant=reject, object_pairs_hook=pairs)
    except (ValueError, UnicodeDecodeError, RecursionError):
        print("not JSON that JavaScript reads the same")
        return 1
    if not exact(doc):
        print("a number JavaScript would round")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
