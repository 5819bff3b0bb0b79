#!/bin/sh
# SPDX-License-Identifier: MIT
# test_fuzz_smoke.sh: a short run of every libFuzzer target (tests/fuzz/fuzz_*.c), so that
# `make test` replays the whole seed corpus (which holds every input a fuzzer ever found) and
# fuzzes each target for FUZZ_SMOKE_SECONDS (default 10) under ASan and UBSan. Builds
# build-fuzz/ first (incremental). Skips (77) when clang or libFuzzer is missing.
set -u
cd "$(dirname "$0")/../.."
CC_FUZZ=${FUZZ_CC:-clang}
if ! command -v "$CC_FUZZ" >/dev/null 2>&1; then
    echo "skip: $CC_FUZZ is not installed (Debian: clang-14 libclang-rt-14-dev)"
    exit 77
fi
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
printf '#include <stddef.h>\n#include <stdint.h>\nint LLVMFuzzerTestOneInput(const uint8_t *d, size_t n) { (void)d; (void)n; return 0; }\n' >"$T/p.c"
if ! "$CC_FUZZ" -fsanitize=fuzzer,address,undefined "$T/p.c" -o "$T/p" >"$T/p.log" 2>&1; then
    cat "$T/p.log"
    echo "skip: $CC_FUZZ cannot link -fsanitize=fuzzer (Debian: libclang-rt-14-dev)"
    exit 77
fi
if ! make -s FUZZ_CC="$CC_FUZZ" fuzz-build -j2 >"$T/build.log" 2>&1; then
    tail -n 30 "$T/build.log"
    echo "FAIL the fuzz targets do not build"
    exit 1
fi
sh tests/fuzz/run.sh "${FUZZ_SMOKE_SECONDS:-10}"
