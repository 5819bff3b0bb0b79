#!/bin/sh
# SPDX-License-Identifier: MIT
# deps.sh GROUP...: installs the Debian packages of config/packages/GROUP.txt that are missing
# (groups: service, test, bench). As root it runs apt-get; otherwise it prints the exact command.
set -eu
here=$(dirname "$0")
[ $# -gt 0 ] || set -- service
missing=""
for g in "$@"; do
    list=$here/packages/$g.txt
    [ -f "$list" ] || { echo "deps: no package group '$g' ($list)" >&2; exit 2; }
    for p in $(sed 's/#.*//' "$list"); do
        case " $missing " in *" $p "*) continue ;; esac
        if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
            missing="$missing $p"
        fi
    done
done
[ -z "$missing" ] && exit 0
if [ "$(id -u)" = 0 ]; then
    echo "deps: installing$missing"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq || true
    apt-get install -y -qq --no-install-recommends $missing
else
    echo "deps: missing packages; run as root:"
    echo "  apt-get install -y --no-install-recommends$missing"
    exit 1
fi
