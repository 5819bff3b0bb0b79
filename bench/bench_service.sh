#!/bin/sh
# SPDX-License-Identifier: MIT
# bench_service.sh: make bench entry for bench/service.sh
exec sh "$(dirname "$0")/service.sh"
