#!/bin/sh
# SPDX-License-Identifier: MIT
# embed.sh NAME FILE: prints a C file defining `const char NAME[]` with FILE's text.
# (? is escaped too: C11 would read ??= and its kin in the text as trigraphs.)
set -eu
name=$1
file=$2
printf '/* generated from %s by config/embed.sh: do not edit */\n' "$file"
printf 'const char %s[] =\n' "$name"
sed -e 's/\\/\\\\/g' -e 's/"/\\"/g' -e 's/?/\\?/g' -e 's/^/"/' -e 's/$/\\n"/' "$file"
printf ';\n'
