#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""The job-spec corpus: python3-jsonschema and `velum-solve --validate` must agree on every file.

tests/specs/valid/*.json     both accept; the normalized output validates under the schema and has
                             the defaults filled in.
tests/specs/invalid/*.json   one mistake each that JSON Schema itself decides: both reject, and
                             the C output names every pointer of NAME.expect (one per line) --
                             and so does python3-jsonschema (somewhere in its error tree).
tests/specs/semantic/*.json  mistakes only C can decide (cross-field rules, duplicate keys, study
                             variants): the schema accepts, C rejects naming the expected pointers.

Plus the limits: every problem at once, exit codes, unreadable files, size, depth and non-finite
numbers. The whole document is written "/" in the C output and in .expect files.
Run with /usr/bin/python3 (Debian's, which has jsonschema); VELUM_BUILD picks the build tree."""
import copy
import glob
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
TOP = os.path.dirname(os.path.dirname(HERE))
BUILD = os.environ.get("VELUM_BUILD", "build")
SOLVE = os.path.join(TOP, BUILD, "bin", "velum-solve")
SCHEMA_PATH = os.path.join(TOP, "solver", "scene", "job-spec.schema.json")

try:
    import jsonschema
except ImportError:
    print("python3-jsonschema is not installed")
    sys.exit(77)
if not os.access(SOLVE, os.X_OK):
    print(f"{SOLVE} is not built")
    sys.exit(77)

with open(SCHEMA_PATH) as f:
    SCHEMA = json.load(f)
jsonschema.Draft202012Validator.check_schema(SCHEMA)
VALIDATOR = jsonschema.Draft202012Validator(SCHEMA)

failures = []


def fail(msg):
    failures.append(msg)
    print("FAIL", msg)


def run_validate(path):
    p = subprocess.run([SOLVE, "--validate", path], capture_output=True, text=True, timeout=60)
    return p.returncode, p.stdout, p.stderr


def problem_pointers(stderr):
    """Pointers of the 'pointer: message' lines (the first line is the summary)."""
    ptrs = []
    for line in stderr.splitlines()[1:]:
        if ": " in line:
            ptrs.append(line.split(": ", 1)[0])
    return ptrs


def py_pointer(path):
    if not path:
        return "/"
    return "".join("/" + str(t).replace("~", "~0").replace("/", "~1") for t in path)


def py_error_pointers(errors):
    """Every instance pointer in the error tree (python-jsonschema nests the errors of
    anyOf/oneOf/not branches in .context)."""
    out = set()
    stack = list(errors)
    while stack:
        e = stack.pop()
        here = list(e.absolute_path)
        if e.validator == "required" and isinstance(e.instance, dict):
            # C names the missing key, python the object that lacks it
            out.update(py_pointer(here + [k]) for k in e.validator_value if k not in e.instance)
        elif e.validator == "additionalProperties" and isinstance(e.instance, dict):
            known = e.schema.get("properties", {})
            out.update(py_pointer(here + [k]) for k in e.instance if k not in known)
        else:
            out.add(py_pointer(here))
        stack.extend(e.context or [])
    return out


def read_expect(path):
    with open(path) as f:
        return [line.strip() for line in f if line.strip()]


def load(path):
    with open(path) as f:
        return json.load(f)


def get(doc, dotted):
    for k in dotted.split("."):
        doc = doc[k]
    return doc


def check_valid(path):
    name = os.path.relpath(path, HERE)
    spec = load(path)
    errs = list(VALIDATOR.iter_errors(spec))
    if errs:
        fail(f"{name}: python-jsonschema rejects a valid spec: "
             + "; ".join(f"{py_pointer(e.absolute_path)}: {e.message}" for e in errs))
    rc, out, err = run_validate(path)
    if rc != 0:
        fail(f"{name}: velum-solve --validate exit {rc}: {err.strip()}")
        return
    try:
        norm = json.loads(out)
    except ValueError as e:
        fail(f"{name}: normalized output is not JSON: {e}")
        return
    nerrs = list(VALIDATOR.iter_errors(norm))
    if nerrs:
        fail(f"{name}: normalized spec does not validate: "
             + "; ".join(f"{py_pointer(e.absolute_path)}: {e.message}" for e in nerrs))
    # defaults filled in, given values kept
    membrane = spec["model"] == "membrane"
    expect_defaults = {"version": 1, "output.frames": 1, "initial.perturbation": 0,
                       "initial.stretch": [1, 1]}
    if membrane:
        expect_defaults.update({"solver.tolerance": 1e-8, "solver.max_steps": 200000,
                                "solver.load_steps": 1, "solver.damping": "kinetic",
                                "solver.method": "dynamic_relaxation", "solver.threads": 1,
                                "material.wrinkling": True})
        if spec["material"]["law"] != "laminate":
            expect_defaults.update({"material.density": 1000, "material.expansion": 0,
                                    "material.reference_temperature": 293.15})
    else:
        expect_defaults.update({"solver.dt": "auto", "solver.safety": 0.8,
                                "solver.method": "velocity_verlet", "solver.threads": 1,
                                "solver.damping": 0, "material.expansion": 0,
                                "material.reference_temperature": 293.15})
    for dotted, value in expect_defaults.items():
        try:
            given = get(spec, dotted)
        except (KeyError, TypeError):
            given = None
        want = value if given is None else given
        try:
            have = get(norm, dotted)
        except (KeyError, TypeError):
            fail(f"{name}: normalized spec lacks {dotted}")
            continue
        if have != want:
            fail(f"{name}: normalized {dotted} = {have!r}, expected {want!r}")
    if membrane and spec["material"]["law"] == "laminate":
        for i, layer in enumerate(norm["material"]["layers"]):
            for k, v in (("density", 1000), ("expansion", 0), ("reference_temperature", 293.15)):
                want = spec["material"]["layers"][i].get(k, v)
                if layer.get(k) != want:
                    fail(f"{name}: layer {i} {k} = {layer.get(k)!r}, expected {want!r}")
    if "fields" not in norm.get("output", {}) or not norm["output"]["fields"]:
        fail(f"{name}: normalized spec has no output.fields")
    elif "fields" in spec.get("output", {}) and norm["output"]["fields"] != spec["output"]["fields"]:
        fail(f"{name}: output.fields changed from {spec['output']['fields']} to "
             f"{norm['output']['fields']}")
    # everything the user gave is kept as given (apart from the filled-in additions)
    def contains(a, b, where):
        if isinstance(a, dict):
            for k in a:
                if not isinstance(b, dict) or k not in b:
                    fail(f"{name}: normalized spec lost {where}/{k}")
                else:
                    contains(a[k], b[k], f"{where}/{k}")
        elif isinstance(a, list):
            if not isinstance(b, list) or len(a) != len(b):
                fail(f"{name}: normalized spec changed {where}")
            else:
                for i, (x, y) in enumerate(zip(a, b)):
                    contains(x, y, f"{where}/{i}")
        elif a != b:
            fail(f"{name}: normalized {where} = {b!r}, given {a!r}")
    contains(spec, norm, "")
    # the normalized spec is a fixed point
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as t:
        t.write(out)
    try:
        rc2, out2, err2 = run_validate(t.name)
    finally:
        os.unlink(t.name)
    if rc2 != 0 or json.loads(out2) != norm:
        fail(f"{name}: validating the normalized spec again changes it (exit {rc2}) {err2.strip()}")


def check_rejected(path, schema_accepts):
    name = os.path.relpath(path, HERE)
    expect_path = path[:-len(".json")] + ".expect"
    if not os.path.exists(expect_path):
        fail(f"{name}: no .expect file")
        return
    expected = read_expect(expect_path)
    if not expected:
        fail(f"{name}: empty .expect file")
    try:
        spec = load(path)
        parsed = True
    except ValueError:
        parsed = False  # not JSON for python either (only allowed for semantic: duplicate keys)
    if parsed:
        errs = list(VALIDATOR.iter_errors(spec))
        if schema_accepts and errs:
            fail(f"{name}: python-jsonschema rejects a spec only C should reject: "
                 + "; ".join(f"{py_pointer(e.absolute_path)}: {e.message}" for e in errs))
        if not schema_accepts:
            if not errs:
                fail(f"{name}: python-jsonschema accepts an invalid spec")
            else:
                have = py_error_pointers(errs)
                for p in expected:
                    if p not in have:
                        fail(f"{name}: python-jsonschema does not name {p} (it names "
                             f"{sorted(have)})")
    elif not schema_accepts:
        fail(f"{name}: invalid/ holds only valid JSON with schema mistakes")
    rc, out, err = run_validate(path)
    if rc != 2:
        fail(f"{name}: velum-solve --validate exit {rc}, expected 2")
    if out.strip():
        fail(f"{name}: rejected spec printed a normalized spec")
    ptrs = problem_pointers(err)
    for p in expected:
        if p not in ptrs:
            fail(f"{name}: C output does not name {p}:\n{err}")
    if parsed and not schema_accepts:
        # one mistake, one problem line (x-message and "the other keywords repeat the type error"
        # keep it to one); a second line means the message is noisy
        if len(ptrs) != len(expected):
            fail(f"{name}: {len(ptrs)} problem lines for {len(expected)} expected:\n{err}")


def write_tmp(text, suffix=".json"):
    fd, p = tempfile.mkstemp(suffix=suffix)
    with os.fdopen(fd, "w") as f:
        f.write(text)
    return p


def check_limits():
    base = load(os.path.join(HERE, "valid", "membrane_rectangle_minimal.json"))
    # every problem at once: three independent mistakes give three lines
    s = copy.deepcopy(base)
    s["colour"] = "red"
    s["geometry"]["width"] = -1
    s["material"]["thickness"] = "thin"
    p = write_tmp(json.dumps(s))
    rc, out, err = run_validate(p)
    os.unlink(p)
    ptrs = problem_pointers(err)
    if rc != 2 or sorted(ptrs) != ["/colour", "/geometry/width", "/material/thickness"]:
        fail(f"three mistakes: exit {rc}, lines {ptrs}")
    if "(3 problems)" not in err:
        fail(f"three mistakes: summary line does not count 3: {err.splitlines()[:1]}")
    # problems sorted by pointer
    if ptrs != sorted(ptrs):
        fail(f"problems not sorted: {ptrs}")
    # a schema mistake and a cross-field one are both reported? The cross-field checks run on a
    # schema-valid spec only (they read typed values), so only the schema one is expected here.
    # missing file -> 4 with a message
    rc, out, err = run_validate("/nonexistent/velum/spec.json")
    if rc != 4 or "/nonexistent/velum/spec.json" not in err:
        fail(f"missing file: exit {rc}, stderr {err!r}")
    # unreadable file (a directory cannot be read as a spec)
    d = tempfile.mkdtemp()
    rc, out, err = run_validate(d)
    os.rmdir(d)
    if rc != 4 or not err.strip():
        fail(f"directory as spec: exit {rc}, stderr {err!r}")
    if os.geteuid() != 0:  # root reads any file whatever its mode
        p = write_tmp(json.dumps(base))
        os.chmod(p, 0)
        rc, out, err = run_validate(p)
        os.unlink(p)
        if rc != 4 or "cannot open" not in err:
            fail(f"unreadable file: exit {rc}, stderr {err!r}")
    # a 2 MiB spec (valid JSON: a long name is padded by whitespace) is rejected
    text = json.dumps(base)
    big = text[:-1] + " " * (2 * 1024 * 1024 - len(text)) + "}"
    p = write_tmp(big)
    rc, out, err = run_validate(p)
    os.unlink(p)
    if rc != 2 or "limit" not in err:
        fail(f"2 MiB spec: exit {rc}, stderr {err[:300]!r}")
    # nesting: 32 levels are accepted by the depth limit (the schema then rejects the unknown
    # key), 33 are refused as too deep
    def nested(n):
        s = copy.deepcopy(base)
        v = 0
        for _ in range(n - 1):  # the spec object itself is level 1
            v = [v]
        s["name"] = v
        return s
    for depth, too_deep in ((32, False), (33, True), (200, True)):
        p = write_tmp(json.dumps(nested(depth)))
        rc, out, err = run_validate(p)
        os.unlink(p)
        says_deep = "nested more than 32" in err
        if rc != 2 or says_deep != too_deep:
            fail(f"nesting {depth}: exit {rc}, too-deep message {says_deep}: {err[:300]!r}")
    # non-finite numbers are not JSON
    for bad in ("NaN", "Infinity", "-Infinity", "1e999", "-1e999"):
        text = json.dumps(base).replace('"width": 1.0', f'"width": {bad}')
        assert bad in text
        p = write_tmp(text)
        rc, out, err = run_validate(p)
        os.unlink(p)
        if rc != 2 or "not valid JSON" not in err:
            fail(f"width {bad}: exit {rc}, stderr {err!r}")
    # not JSON at all / empty file
    for text in ("", "{", "{\"model\": \"membrane\",}"):
        p = write_tmp(text)
        rc, out, err = run_validate(p)
        os.unlink(p)
        if rc != 2 or "not valid JSON" not in err:
            fail(f"text {text!r}: exit {rc}, stderr {err!r}")


def main():
    valid = sorted(glob.glob(os.path.join(HERE, "valid", "*.json")))
    invalid = sorted(glob.glob(os.path.join(HERE, "invalid", "*.json")))
    semantic = sorted(glob.glob(os.path.join(HERE, "semantic", "*.json")))
    if len(valid) < 25 or len(invalid) < 40 or not semantic:
        fail(f"corpus too small: {len(valid)} valid, {len(invalid)} invalid, "
             f"{len(semantic)} semantic")
    for p in valid:
        check_valid(p)
    for p in invalid:
        check_rejected(p, schema_accepts=False)
    for p in semantic:
        check_rejected(p, schema_accepts=True)
    for d in ("invalid", "semantic"):
        for e in glob.glob(os.path.join(HERE, d, "*.expect")):
            if not os.path.exists(e[:-len(".expect")] + ".json"):
                fail(f"{os.path.relpath(e, HERE)}: no matching .json")
    check_limits()
    print(f"{len(valid)} valid, {len(invalid)} invalid, {len(semantic)} semantic specs; "
          f"{len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
