#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""docs/job-spec.md and the served schema (solver/scene/job-spec.schema.json) cannot drift.

- every property name in the schema appears as a component of a key documented in `code` in the
  first column of a table of docs/job-spec.md (`geometry.width`, `loads[].type`, ...);
- every such documented key component is a property name of the schema;
- every string the schema allows as a value (enum / const) is named in `code` in the docs;
- every ```json example that is a whole spec (has "model") validates under the schema, and under
  `velum-solve --validate` when it is built.
Run with /usr/bin/python3 (Debian's, which has jsonschema)."""
import json
import os
import re
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
TOP = os.path.dirname(os.path.dirname(HERE))
DOC = os.path.join(TOP, "docs", "job-spec.md")
SCHEMA_PATH = os.path.join(TOP, "solver", "scene", "job-spec.schema.json")
SOLVE = os.path.join(TOP, os.environ.get("VELUM_BUILD", "build"), "bin", "velum-solve")

with open(SCHEMA_PATH) as f:
    SCHEMA = json.load(f)
with open(DOC) as f:
    TEXT = f.read()

failures = []


def fail(msg):
    failures.append(msg)
    print("FAIL", msg)


def schema_names(node, props, values):
    if isinstance(node, dict):
        for k, v in node.items():
            if k == "properties" and isinstance(v, dict):
                props.update(v.keys())
            if k == "enum" and isinstance(v, list):
                values.update(x for x in v if isinstance(x, str))
            if k == "const" and isinstance(v, str):
                values.add(v)
            schema_names(v, props, values)
    elif isinstance(node, list):
        for v in node:
            schema_names(v, props, values)


def table_first_cells_are_keys(text):
    """Which tables document keys: those whose header's first column is 'key'."""
    rows = []
    in_code = False
    in_key_table = False
    for line in text.splitlines():
        if line.startswith("```"):
            in_code = not in_code
            continue
        if in_code:
            continue
        if not line.startswith("|"):
            in_key_table = False
            continue
        cells = [c.strip() for c in line.split("|")[1:-1]]
        if cells and cells[0] == "key":
            in_key_table = True
            continue
        if in_key_table and not line.startswith("|---"):
            rows.append(cells[0])
    return rows


def main():
    props, values = set(), set()
    schema_names(SCHEMA, props, values)
    key_cells = table_first_cells_are_keys(TEXT)
    if not key_cells:
        fail("docs/job-spec.md has no key tables")
    documented = set()
    for cell in key_cells:
        codes = re.findall(r"`([^`]+)`", cell)
        if not codes:
            fail(f"key table row without a `key`: {cell!r}")
        for code in codes:
            for part in code.split("."):
                documented.add(part.replace("[]", ""))
    for p in sorted(props - documented):
        fail(f"schema property {p!r} is not documented in a key table of docs/job-spec.md")
    for d in sorted(documented - props):
        fail(f"docs/job-spec.md documents {d!r}, which is not a property of the schema")
    prose = re.sub(r"```.*?```", "", TEXT, flags=re.S)  # inline code only, not code blocks
    code_spans = set(re.findall(r"`([^`]+)`", prose))
    code_words = set()
    for c in code_spans:
        code_words.update(re.findall(r"[A-Za-z_][A-Za-z0-9_]*", c))
    for v in sorted(values):
        if v not in code_words and f'"{v}"' not in code_spans:
            fail(f"schema value {v!r} is not named in `code` in docs/job-spec.md")
    # examples
    try:
        import jsonschema
        validator = jsonschema.Draft202012Validator(SCHEMA)
    except ImportError:
        validator = None
    blocks = re.findall(r"```json\n(.*?)```", TEXT, re.S)
    n_examples = 0
    for i, block in enumerate(blocks):
        try:
            spec = json.loads(block)
        except ValueError as e:
            fail(f"json example {i} does not parse: {e}")
            continue
        if not isinstance(spec, dict) or "model" not in spec:
            continue
        n_examples += 1
        if validator is not None:
            for e in validator.iter_errors(spec):
                fail(f"json example {i}: schema: {list(e.absolute_path)}: {e.message}")
        if os.access(SOLVE, os.X_OK):
            fd, path = tempfile.mkstemp(suffix=".json")
            with os.fdopen(fd, "w") as f:
                f.write(block)
            p = subprocess.run([SOLVE, "--validate", path], capture_output=True, text=True,
                               timeout=60)
            os.unlink(path)
            if p.returncode != 0:
                fail(f"json example {i}: velum-solve --validate exit {p.returncode}: {p.stderr}")
    if n_examples < 8:
        fail(f"only {n_examples} whole-spec examples in docs/job-spec.md")
    print(f"{len(props)} schema properties, {len(documented)} documented key names, "
          f"{len(values)} schema values, {n_examples} examples; {len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
