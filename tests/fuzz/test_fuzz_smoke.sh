#!/bin/sh
# SPDX-License-Identifier: MIT
# test_fuzz_smoke.sh: a short run of every libFuzzer target (tests/fuzz/fuzz_*.c), so that
# `make test` replays the whole seed corpus (which holds every input a fuzzer ever found) and
# fuzzes each target for FUZZ_SMOKE_SECONDS (default 10) under ASan and UBSan. Builds
# build-fuzz/ first (incremental). The compiler is FUZZ_CC, else clang-14 (Debian's name,
# config/packages/fuzz.txt), else clang. First each target runs every seed file once by name
# (libFuzzer's replay mode: a crash on any of them fails the test, and the count of inputs it
# ran must equal the count of seed files); then tests/fuzz/run.sh fuzzes from the corpus.
# Skips (77) when no clang or no libFuzzer is installed (a failure under CI=true).
set -u
cd "$(dirname "$0")/../.."
CC_FUZZ=${FUZZ_CC:-$(command -v clang-14 || command -v clang)}
if [ -z "$CC_FUZZ" ] || ! command -v "$CC_FUZZ" >/dev/null 2>&1; then
    echo "skip: neither clang-14 nor clang is installed (Debian: clang-14 libclang-rt-14-dev libfuzzer-14-dev)"
    exit 77
fi
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
printf '#include <stddef.h>\n#include <stdint.h>\nint LLVMFuzzerTestOneInput(const uint8_t *d, size_t n) { (void)d; (void)n; return 0; }\n' >"$T/p.c"
if ! "$CC_FUZZ" -fsanitize=fuzzer,address,undefined "$T/p.c" -o "$T/p" >"$T/p.log" 2>&1; then
    cat "$T/p.log"
    echo "skip: $CC_FUZZ cannot link -fsanitize=fuzzer (Debian: libfuzzer-14-dev libclang-rt-14-dev)"
    exit 77
fi
if ! make -s FUZZ_CC="$CC_FUZZ" fuzz-build -j2 >"$T/build.log" 2>&1; then
    tail -n 30 "$T/build.log"
    echo "FAIL the fuzz targets do not build"
    exit 1
fi
bad=0
for src in tests/fuzz/fuzz_*.c; do
    t=$(basename "$src" .c)
    seeds=$(find "tests/fuzz/corpus/$t" -type f | sort)
    n=$(echo "$seeds" | grep -c .)
    if [ "$n" -eq 0 ]; then
        echo "FAIL $t: no seed corpus in tests/fuzz/corpus/$t"
        bad=1
        continue
    fi
    # shellcheck disable=SC2086 # one argument per seed file (names have no spaces)
    ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1 \
    UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
        "build-fuzz/$t" -timeout=10 -rss_limit_mb=2048 $seeds >"$T/$t.replay" 2>&1
    rc=$?
    ran=$(grep -c '^Executed ' "$T/$t.replay")
    if [ $rc -ne 0 ] || [ "$ran" -ne "$n" ]; then
        echo "FAIL $t: replay of $n seed inputs ran $ran of them (rc $rc)"
        grep -m 5 -E 'ERROR|SUMMARY|runtime error|Running' "$T/$t.replay" | sed 's/^/    /'
        bad=1
    else
        echo "ok   $t: replayed all $n seed inputs, no crash, leak or UB"
    fi
done
sh tests/fuzz/run.sh "${FUZZ_SMOKE_SECONDS:-10}" || bad=1
exit $bad
