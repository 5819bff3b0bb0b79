#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""openapi.py: merges the fragments docs/openapi/*.json into docs/openapi.json.

Each fragment is an OpenAPI-shaped object. base.json holds the document's head (openapi, info,
servers, security, ...); every fragment may have `paths`, `components` and `tags`. The merge is
the union of the paths (a path in several fragments is the union of its operations), of each
components map (schemas, responses, parameters, headers, ...) and of the tags (by name). The
same operation, component or tag in two fragments is an error that names both files.

    python3 config/openapi.py            # writes docs/openapi.json
    python3 config/openapi.py --check    # exit 1 when docs/openapi.json is not what it would write

The build embeds the committed docs/openapi.json (no Python in the build); tests/api/
test_openapi.sh runs --check.
"""
import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FRAGS = os.path.join(ROOT, "docs", "openapi")
OUT = os.path.join(ROOT, "docs", "openapi.json")
HEAD_KEYS = ("openapi", "jsonSchemaDialect", "info", "servers", "security", "externalDocs")
BODY_KEYS = ("tags", "paths", "components")


class MergeError(Exception):
    pass


def load(path):
    with open(path, encoding="utf-8") as f:
        try:
            doc = json.load(f, object_pairs_hook=no_duplicates(path))
        except json.JSONDecodeError as e:
            raise MergeError(f"{path}:{e.lineno}:{e.colno}: {e.msg}") from None
    if not isinstance(doc, dict):
        raise MergeError(f"{path}: not a JSON object")
    return doc


def no_duplicates(path):
    def hook(pairs):
        out = {}
        for k, v in pairs:
            if k in out:
                raise MergeError(f"{path}: key {k!r} twice in one object")
            out[k] = v
        return out
    return hook


def merge_map(dst, src, owner, what, name):
    for k, v in src.items():
        if k in dst:
            raise MergeError(f"{what} {k!r} is in both {owner[k]} and {name}")
        dst[k] = v
        owner[k] = name


def merge(names):
    """names: fragment file names, base.json first. Returns the merged document."""
    doc = {}
    paths, path_owner = {}, {}
    comps, comp_owner = {}, {}
    tags, tag_owner = [], {}
    for name in names:
        frag = load(os.path.join(FRAGS, name))
        allowed = BODY_KEYS + (HEAD_KEYS if name == "base.json" else ())
        extra = sorted(set(frag) - set(allowed))
        if extra:
            raise MergeError(f"{name}: keys {extra} are not allowed here (allowed: {list(allowed)})")
        for k in HEAD_KEYS:
            if k in frag:
                doc[k] = frag[k]
        for tag in frag.get("tags", []):
            merge_map(tag_owner, {tag["name"]: name}, tag_owner, "tag", name)
            tags.append(tag)
        for p, item in frag.get("paths", {}).items():
            into = paths.setdefault(p, {})
            owners = path_owner.setdefault(p, {})
            merge_map(into, item, owners, f"path {p}:", name)
        for kind, m in frag.get("components", {}).items():
            merge_map(comps.setdefault(kind, {}), m, comp_owner.setdefault(kind, {}),
                      f"components.{kind}", name)
    if "openapi" not in doc:
        raise MergeError("base.json must hold the document's head (openapi, info, ...)")
    doc["tags"] = sorted(tags, key=lambda t: t["name"])
    doc["paths"] = paths
    doc["components"] = comps
    return doc


def render():
    names = sorted(n for n in os.listdir(FRAGS) if n.endswith(".json"))
    if "base.json" not in names:
        raise MergeError(f"{FRAGS}/base.json is missing")
    names.remove("base.json")
    return json.dumps(merge(["base.json"] + names), indent=2, ensure_ascii=False) + "\n"


def main(argv):
    try:
        text = render()
    except (MergeError, OSError) as e:
        print(f"openapi.py: {e}", file=sys.stderr)
        return 2
    if argv[1:] == ["--check"]:
        try:
            with open(OUT, encoding="utf-8") as f:
                now = f.read()
        except OSError as e:
            print(f"openapi.py: {e}", file=sys.stderr)
            return 1
        if now != text:
            print("openapi.py: docs/openapi.json is not the merge of docs/openapi/*.json; "
                  "run python3 config/openapi.py and commit it", file=sys.stderr)
            return 1
        return 0
    if argv[1:]:
        print("usage: openapi.py [--check]", file=sys.stderr)
        return 2
    with open(OUT + ".tmp", "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(OUT + ".tmp", OUT)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
