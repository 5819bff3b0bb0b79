# SPDX-License-Identifier: MIT
"""test_preview_render.py: preview.svg as a browser draws it (issue 9; velum/preview.h).

The C writer (solver/output/preview.c) writes four sample previews through
`test_preview --write-sample DIR` (tests/unit/test_preview.c): a sheared membrane with taut,
wrinkled and slack cells (40 x 24 cells, and 500 x 450 cells, over the cap, merged), a cracked plate coloured by damage, the same plate coloured by
|displacement|, and a 5-row work-precision study. Each is rendered by headless Chromium (Debian's
`chromium`) to an 800 x 600 PNG, which is decoded here in pure Python (zlib) and checked:

- not blank: at least MIN_INK of the pixels differ from white, and there are at least
  MIN_COLOURS distinct colours (anti-aliased shapes and text give hundreds);
- text was drawn: dark (near-black) pixels are present;
- the colours the preview promises are on the screen: the Okabe-Ito state colours of the membrane
  maps, both ends of the viridis scale and (nearly) all its 64 levels on the damage maps, the point colour and the two guide colours
  of the study plot. Solid fills keep their exact sRGB value inside a shape; lines 1.4 px wide are
  anti-aliased, so they are matched within LINE_TOL per channel.

If Chromium is not installed the test skips (exit 77, reason on the last line; a failure under
CI=true, whose package list installs it). Once Chromium is there, a problem on a sample (it does
not start, times out or writes no screenshot) is a failure of that sample: the other samples are
still rendered and checked, and every failure found is reported.
VELUM_PREVIEW_PNG=DIR keeps the PNGs there for a person to look at.
Run with /usr/bin/python3. Exit 0 pass, 77 skip, 1 fail.
"""

import os
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("VELUM_BUILD", "build")
WIDTH, HEIGHT = 800, 600
MIN_INK = 0.03        # fraction of non-white pixels; the smallest sample (study) inks ~8%
MIN_COLOURS = 50
FILL_TOL = 2          # per channel, solid fills (exact in the interior; 2 for colour rounding)
LINE_TOL = 40         # per channel, anti-aliased lines
CHROMIUM_TIMEOUT = 120

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)
    else:
        print("ok:", what)


def skip(reason):
    print(reason)
    sys.exit(77)


# ---- the sample writer --------------------------------------------------------------------

def driver(tmp):
    """The unit-test binary from the build, else compiled here against build/libvelum.a."""
    exe = os.path.join(ROOT, BUILD, "tests", "test_preview")
    if os.access(exe, os.X_OK):
        return exe
    lib = os.path.join(ROOT, BUILD, "libvelum.a")
    if not os.path.exists(lib):
        print("FAIL: %s not built (run make first)" % lib)
        sys.exit(1)
    exe = os.path.join(tmp, "test_preview")
    flags = subprocess.run(["pkg-config", "--cflags", "--libs", "jansson", "hdf5"],
                           capture_output=True, text=True, check=True).stdout.split()
    cmd = ["cc", "-std=c11", "-D_POSIX_C_SOURCE=200809L", "-D_DEFAULT_SOURCE", "-O1",
           "-I" + os.path.join(ROOT, "include"), "-I" + os.path.join(ROOT, "tests/unit"),
           "-o", exe, os.path.join(ROOT, "tests/unit/test_preview.c"), lib] + flags + \
          ["-lm", "-fopenmp"]
    subprocess.run(cmd, check=True)
    return exe


# ---- PNG decoding (8-bit RGB / RGBA, non-interlaced: what Chromium writes) -----------------

def paeth(a, b, c):
    p = a + b - c
    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
    if pa <= pb and pa <= pc:
        return a
    return b if pb <= pc else c


def decode_png(path):
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG")
    pos, idat, ihdr = 8, [], None
    while pos < len(data):
        (n,) = struct.unpack(">I", data[pos:pos + 4])
        kind = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + n]
        pos += 12 + n
        if kind == b"IHDR":
            ihdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            break
    w, h, depth, ctype, _, _, interlace = ihdr
    if depth != 8 or ctype not in (2, 6) or interlace != 0:
        raise ValueError("unsupported PNG: depth %d colour type %d interlace %d"
                         % (depth, ctype, interlace))
    bpp = 3 if ctype == 2 else 4
    raw = zlib.decompress(b"".join(idat))
    stride = w * bpp
    rows, prev, off = [], bytearray(stride), 0
    for _ in range(h):
        f = raw[off]
        line = bytearray(raw[off + 1:off + 1 + stride])
        off += 1 + stride
        if f == 1:
            for i in range(bpp, stride):
                line[i] = (line[i] + line[i - bpp]) & 0xFF
        elif f == 2:
            for i in range(stride):
                line[i] = (line[i] + prev[i]) & 0xFF
        elif f == 3:
            for i in range(stride):
                left = line[i - bpp] if i >= bpp else 0
                line[i] = (line[i] + ((left + prev[i]) >> 1)) & 0xFF
        elif f == 4:
            for i in range(stride):
                left = line[i - bpp] if i >= bpp else 0
                up_left = prev[i - bpp] if i >= bpp else 0
                line[i] = (line[i] + paeth(left, prev[i], up_left)) & 0xFF
        elif f != 0:
            raise ValueError("bad PNG filter %d" % f)
        rows.append(bytes(line))
        prev = line
    pixels = []
    for line in rows:
        for i in range(0, stride, bpp):
            pixels.append((line[i], line[i + 1], line[i + 2]))
    return w, h, pixels


def near(pixels, hexcol, tol):
    r, g, b = int(hexcol[1:3], 16), int(hexcol[3:5], 16), int(hexcol[5:7], 16)
    return sum(1 for (pr, pg, pb) in pixels
               if abs(pr - r) <= tol and abs(pg - g) <= tol and abs(pb - b) <= tol)


# ---- rendering ------------------------------------------------------------------------------

def chromium():
    for name in ("chromium", "chromium-browser"):
        exe = shutil.which(name)
        if exe:
            return exe
    skip("chromium not installed (Debian package chromium)")


def render(exe, svg, png, tmp, name):
    """Screenshots svg to png; False (with the failure recorded) when Chromium does not."""
    profile = tempfile.mkdtemp(prefix="chromium-profile-", dir=tmp)
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
           "--no-first-run", "--disable-background-networking", "--disable-component-update",
           "--disable-sync", "--hide-scrollbars", "--user-data-dir=" + profile,
           "--screenshot=" + png, "--window-size=%d,%d" % (WIDTH, HEIGHT),
           "file://" + os.path.abspath(svg)]
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=CHROMIUM_TIMEOUT)
    except subprocess.TimeoutExpired:
        check(False, "%s: chromium did not finish a screenshot in %d s" % (name, CHROMIUM_TIMEOUT))
        return False
    tail = (p.stderr or p.stdout or "").strip().splitlines()[-3:]
    check(os.path.exists(png), "%s: chromium wrote a screenshot (rc %d)%s"
          % (name, p.returncode, "" if os.path.exists(png) else ": " + " | ".join(tail)))
    return os.path.exists(png)


# ---- what each picture must show ------------------------------------------------------------

EXPECT = {
    # name: [(what, colour, tolerance, minimum pixel count)]
    "membrane": [("taut fill (Okabe-Ito sky blue)", "#56B4E9", FILL_TOL, 2000),
                 ("wrinkled fill (Okabe-Ito orange)", "#E69F00", FILL_TOL, 2000),
                 ("slack fill (Okabe-Ito yellow)", "#F0E442", FILL_TOL, 300),
                 ("tension segments (black)", "#000000", LINE_TOL, 300)],
    "merged": [("taut squares", "#56B4E9", FILL_TOL, 2000),
               ("wrinkled squares", "#E69F00", FILL_TOL, 2000),
               ("slack squares", "#F0E442", FILL_TOL, 300)],
    "damage": [("intact nodes (viridis 0)", "#440154", FILL_TOL, 2000),
               ("broken nodes (viridis 1)", "#FDE725", FILL_TOL, 200)],
    # the smallest |u| is at a few nodes only; the colour bar adds ~60 pixels of each end
    "displacement": [("smallest |u| (viridis 0)", "#440154", FILL_TOL, 40),
                     ("largest |u| (viridis 1)", "#FDE725", FILL_TOL, 40)],
    "study": [("study points and line", "#0072B2", FILL_TOL, 100),
              ("order-1 guide (vermillion)", "#D55E00", LINE_TOL, 30),
              ("order-2 guide (bluish green)", "#009E73", LINE_TOL, 30)],
}


# The 64 colour levels of the damage scale, as preview.c computes them: viridis at 0, 0.1, ..., 1,
# linearly interpolated, rounded half away from zero (C lround; all values here are positive).
VIRIDIS = [(0x44, 0x01, 0x54), (0x48, 0x24, 0x75), (0x41, 0x44, 0x87), (0x35, 0x5f, 0x8d),
           (0x2a, 0x78, 0x8e), (0x21, 0x91, 0x8c), (0x22, 0xa8, 0x84), (0x44, 0xbf, 0x70),
           (0x7a, 0xd1, 0x51), (0xbd, 0xdf, 0x26), (0xfd, 0xe7, 0x25)]


def levels(n=64):
    out = []
    for l in range(n):
        f = l / (n - 1) * 10.0
        k = min(int(f), 9)
        w = f - k
        out.append(tuple(int((1.0 - w) * VIRIDIS[k][j] + w * VIRIDIS[k + 1][j] + 0.5)
                         for j in range(3)))
    return out


# How many of the 64 levels a smooth field must show on screen, dots and bar together: the bar
# shows all 64 (4.7 px steps), so fewer means the scale was not drawn as promised.
MIN_LEVELS = 60


def main():
    exe = chromium()
    keep = os.environ.get("VELUM_PREVIEW_PNG")
    with tempfile.TemporaryDirectory(prefix="velum-preview-render-") as tmp:
        drv = driver(tmp)
        samples = os.path.join(tmp, "samples")
        os.mkdir(samples)
        subprocess.run([drv, "--write-sample", samples], check=True)
        for name, wants in EXPECT.items():
            svg = os.path.join(samples, name, "preview.svg")
            check(os.path.exists(svg), "%s: preview.svg written" % name)
            if not os.path.exists(svg):
                continue
            png = os.path.join(tmp, name + ".png")
            if not render(exe, svg, png, tmp, name):
                continue
            if keep:
                os.makedirs(keep, exist_ok=True)
                shutil.copy(png, os.path.join(keep, name + ".png"))
            w, h, px = decode_png(png)
            check((w, h) == (WIDTH, HEIGHT), "%s: screenshot is %dx%d" % (name, w, h))
            ink = sum(1 for p in px if p != (255, 255, 255)) / float(len(px))
            colours = len(set(px))
            check(ink >= MIN_INK, "%s: %.1f%% of pixels inked (>= %.0f%%)"
                  % (name, 100 * ink, 100 * MIN_INK))
            check(colours >= MIN_COLOURS, "%s: %d distinct colours (>= %d)"
                  % (name, colours, MIN_COLOURS))
            dark = near(px, "#000000", 60)
            check(dark >= 200, "%s: %d dark pixels of text and lines (>= 200)" % (name, dark))
            if name in ("damage", "displacement"):
                seen = set(px)
                got = sum(1 for c in levels() if c in seen)
                check(got >= MIN_LEVELS, "%s: %d of the 64 viridis levels on screen (>= %d)"
                      % (name, got, MIN_LEVELS))
            for what, col, tol, least in wants:
                n = near(px, col, tol)
                check(n >= least, "%s: %s %s on %d pixels (>= %d)" % (name, what, col, n, least))
    if failures:
        print("%d check(s) failed" % len(failures))
        sys.exit(1)
    print("all previews render")


if __name__ == "__main__":
    main()
