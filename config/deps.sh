#!/bin/sh
# SPDX-License-Identifier: MIT
# deps.sh GROUP...: installs the Debian packages of config/packages/GROUP.txt that are missing
# (groups: service, test, bench, fuzz, fresh). As root it runs apt-get; otherwise it prints the exact
# command and exits 1.
#
# Each line of a list names one package, optionally followed by conditions; `#` starts a comment:
#   libhdf5-dev          the package, installed unless dpkg says it is installed
#   npm cmd=npm          the package, unless a command `npm` is already on PATH (a Node.js from
#                        another source, e.g. nodesource's nodejs with its bundled npm, satisfies
#                        it, where Debian's npm could not be installed beside it)
#   @fuzz                every line of config/packages/fuzz.txt (a group inside a group)
set -eu
here=$(dirname "$0")
[ $# -gt 0 ] || set -- service
missing=""
seen=""

installed() { # package
    dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q 'install ok installed'
}

want() { # package [cmd=COMMAND]...
    p=$1
    shift
    case " $missing " in *" $p "*) return 0 ;; esac
    for c in "$@"; do
        case $c in
            cmd=?*) command -v "${c#cmd=}" >/dev/null 2>&1 && return 0 ;;
            *) echo "deps: unknown condition '$c' for package '$p'" >&2; exit 2 ;;
        esac
    done
    installed "$p" || missing="$missing $p"
}

group() { # name
    case " $seen " in *" $1 "*) return 0 ;; esac
    seen="$seen $1"
    list=$here/packages/$1.txt
    [ -f "$list" ] || { echo "deps: no package group '$1' ($list)" >&2; exit 2; }
    # a copy per group: group() recurses, and the outer loop must keep reading its own list
    sed 's/#.*//; /^[[:space:]]*$/d' "$list" >"$tmp/$1"
    while read -r name cond; do
        case $name in
            @*) group "${name#@}" ;;
            *) want "$name" $cond ;;
        esac
    done <"$tmp/$1"
}

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for g in "$@"; do
    group "$g"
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
