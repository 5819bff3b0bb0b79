#!/bin/sh
# SPDX-License-Identifier: MIT
# docs/img/render.sh: regenerates the pictures of docs/examples.md and docs/physics.md.
#   sh docs/img/render.sh            # every example (about 80 s on 2 cores) and the studies
# Runs each config/examples/*.json with build/bin/velum-solve into a temporary folder and
# renders its preview.svg to docs/img/examples/NAME.png with headless Chromium (800 x 600, the
# size docs/previews.md designs for); the studies of docs/physics.md go to docs/img/study_*.png.
set -eu
cd "$(dirname "$0")/../.."
SOLVE=${VELUM_BUILD:-build}/bin/velum-solve
CHROMIUM=$(command -v chromium || command -v chromium-browser)
TMP=$(mktemp -d /tmp/velum-docs-img.XXXXXX)
trap 'rm -rf "$TMP"' EXIT

render() { # SVG PNG
    "$CHROMIUM" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
        --disable-background-networking --disable-component-update --disable-sync \
        --hide-scrollbars --user-data-dir="$TMP/profile" --screenshot="$2" \
        --window-size=800,600 "file://$(realpath "$1")" >/dev/null 2>&1
}

only=${1:-}
for f in config/examples/*.json docs/img/studies/*.json; do
    n=$(basename "$f" .json)
    [ -n "$only" ] && [ "$only" != "$n" ] && continue
    case $f in
        docs/*) png=docs/img/study_$n.png ;;
        *) png=docs/img/examples/$n.png ;;
    esac
    "$SOLVE" "$f" --out "$TMP/$n" --quiet || echo "render.sh: $n exited $?"
    if [ -f "$TMP/$n/preview.svg" ]; then
        render "$TMP/$n/preview.svg" "$png"
        echo "$png"
    fi
done
