# SPDX-License-Identifier: MIT
# tests/api/npm.sh: sourced (after lib.sh) by the tests that drive outside tools from npm:
# Spectral (lint), Prism (validating proxy) and puppeteer-core (the browser test), at the exact
# versions of package.json / package-lock.json. need_npm installs them with `npm ci` into the
# tree's node_modules/ when it is missing or older than the lock file, and sets NPM_BIN.
need_npm() {
    for tool in node npm; do
        command -v $tool >/dev/null 2>&1 ||
            { echo "skip: $tool is not installed (config/packages/test.txt)"; exit 77; }
    done
    stamp=$ROOT/node_modules/.package-lock.json
    if [ ! -f "$stamp" ] || [ "$ROOT/package-lock.json" -nt "$stamp" ]; then
        echo "npm ci (package-lock.json) ..."
        if ! (cd "$ROOT" && npm ci --no-audit --no-fund --ignore-scripts) >"$TMP/npm.log" 2>&1; then
            echo "npm ci failed:"
            tail -n 20 "$TMP/npm.log"
            exit 1
        fi
    fi
    NPM_BIN=$ROOT/node_modules/.bin
}
