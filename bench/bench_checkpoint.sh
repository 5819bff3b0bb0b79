#!/bin/sh
# SPDX-License-Identifier: MIT
# bench_checkpoint.sh: the cost of checkpoints on the peridynamic bench plate and on a membrane
# run (bench/checkpoint_cost.py: alternated runs with checkpoints off, at the default interval and
# at every chance; the cost of one checkpoint and what it makes at the default interval).
cd "$(dirname "$0")/.." || exit 0
echo "== checkpoint cost (bench/checkpoint_cost.py)"
/usr/bin/python3 bench/checkpoint_cost.py
