#!/bin/sh
# SPDX-License-Identifier: MIT
# fresh_debian.sh: what a new user meets, tried for real (`make fresh-test`; .ci/run runs it
# after `make test`). As root it
#   1. builds a minimal Debian 12 root with mmdebstrap (--variant=apt with git, make and
#      ca-certificates only: no compiler, no pkg-config, no library headers) in a new temporary
#      folder, from Debian's mirrors (bookworm, -updates, -security, as a fresh install has);
#   2. mounts proc, sys (with its cgroup mounts), dev, dev/pts and a new dev/shm into it, gives it the host's name in
#      /etc/hosts (a real machine resolves its own name; slurmctld needs it) and the host's
#      /etc/resolv.conf (apt and npm reach their registries);
#   3. clones the committed HEAD of this repository into /opt/velum there (a clone: what is not
#      committed is not tested);
#   4. runs `make run` there as the very first command, in the background (velumd on a free port:
#      VELUMD_ARGS='--listen 127.0.0.1:0', address read from var/velumd.addr), and does a curl
#      round trip with config/examples/twisted_annulus.json: submit, poll to succeeded, download
#      result.h5 and open it with h5dump; then stops velumd (SIGTERM by pid);
#   5. runs `CI=true make test` there (under CI=true a skip is a failure).
# It fails on any failure, on any skip and when the summary line is missing. Whatever happens
# (failure, Ctrl-C), a trap kills by pid every process still running inside the root, unmounts
# lazily in reverse order, checks that nothing is mounted under the root and only then removes
# it (FRESH_KEEP=1 keeps the files, never the mounts); the logs stay in FRESH_LOGS (default a new
# /var/tmp/velum-fresh-logs.XXXXXX). Nothing is cached between runs: each run
# downloads every package again, so a missing install step cannot hide behind an earlier run.
# Prints the time of each phase (root, packages, build, round trip, make test) at the end.
set -eu
SRC=$(cd "$(dirname "$0")/../.." && pwd)
SUITE=bookworm
MIRROR=http://deb.debian.org/debian
SECURITY=http://deb.debian.org/debian-security
EXAMPLE=config/examples/twisted_annulus.json

die() { echo "fresh: FAIL $*" >&2; exit 1; }
[ "$(id -u)" = 0 ] || die "needs root (mmdebstrap, chroot and mounts); run: sudo make fresh-test"
# the host's own packages for this test (mmdebstrap, the archive keyring): config/packages/fresh.txt
sh "$SRC/config/deps.sh" fresh || die "could not install the fresh group (config/packages/fresh.txt)"
command -v mmdebstrap >/dev/null 2>&1 || die "mmdebstrap is not installed (apt-get install mmdebstrap)"
REV=$(git -C "$SRC" rev-parse HEAD) || die "$SRC is not a git checkout"
git -C "$SRC" diff --quiet HEAD -- 2>/dev/null ||
    echo "fresh: note: uncommitted changes in $SRC are not tested (the root clones $REV)"

WORK=$(mktemp -d /var/tmp/velum-fresh.XXXXXX)
R=$WORK/root
# the logs outlive the root (they are no cache: nothing reads them back)
LOG=${FRESH_LOGS:-$(mktemp -d /var/tmp/velum-fresh-logs.XXXXXX)}
mkdir -p "$LOG"
MOUNTS=""
RUNPID=""

# every process whose root directory is the fresh root (velumd, workers, daemons of the tests)
root_pids() {
    for d in /proc/[0-9]*; do
        [ "$(readlink "$d/root" 2>/dev/null)" = "$R" ] && echo "${d#/proc/}"
    done
    return 0
}

cleanup() {
    rc=$?
    set +e
    trap - EXIT INT TERM
    for sig in TERM KILL; do
        for p in $(root_pids); do kill -s $sig "$p" 2>/dev/null; done
        [ -z "$(root_pids)" ] && break
        sleep 2
    done
    [ -n "$RUNPID" ] && wait "$RUNPID" 2>/dev/null
    for m in $MOUNTS; do # newest first
        umount -l "$m" || echo "fresh: could not unmount $m" >&2
    done
    # and whatever a test mounted inside the root and left (deepest first)
    for m in $(awk -v r="$R" 'index($2, r "/") == 1 { print length($2), $2 }' /proc/self/mounts |
        sort -rn | cut -d' ' -f2); do
        umount -l "$m" || echo "fresh: could not unmount $m" >&2
    done
    if grep -q " $R[/ ]" /proc/self/mounts; then
        echo "fresh: something is still mounted under $R; left in place:" >&2
        grep " $R[/ ]" /proc/self/mounts >&2
        rc=1
    elif [ "${FRESH_KEEP:-0}" = 1 ]; then
        echo "fresh: kept $WORK (nothing mounted)"
    else
        rm -rf --one-file-system "$WORK"
    fi
    echo "fresh: logs in $LOG"
    exit $rc
}
trap cleanup EXIT
trap 'exit 130' INT TERM

now() { date +%s; }
# stamp: prefixes each line with the epoch second it arrived (the phase figures come from these)
stamp() { while IFS= read -r l; do printf '%s %s\n' "$(date +%s)" "$l"; done; }
mnt() { # type, bind or rbind; source; target
    case $1 in
        bind | rbind) mount "--$1" "$2" "$3" ;;
        *) mount -t "$1" "$2" "$3" ;;
    esac
    MOUNTS="$3 $MOUNTS"
}
# in_root COMMAND: runs COMMAND with sh in the repository inside the root, with a clean
# environment as a root login on a fresh machine would have it
in_root() {
    chroot "$R" /usr/bin/env -i HOME=/root LANG=C.UTF-8 TERM=dumb $ROOT_ENV ${IN_ROOT_ENV:-} \
        PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
        /bin/sh -c "cd /opt/velum && $1"
}

echo "fresh: commit $REV, root $R"
t0=$(now)
mmdebstrap --variant=apt --include=git,make,ca-certificates "$SUITE" "$R" \
    "deb $MIRROR $SUITE main" "deb $MIRROR $SUITE-updates main" \
    "deb $SECURITY $SUITE-security main" >"$LOG/mmdebstrap.log" 2>&1 ||
    { tail -n 30 "$LOG/mmdebstrap.log"; die "mmdebstrap failed"; }
t_root=$(($(now) - t0))
echo "fresh: root created in ${t_root} s ($(du -sm "$R" | cut -f1) MiB)"

mnt proc proc "$R/proc"
# /sys with its submounts: the cgroup hierarchy that systemd mounts on a real machine, which
# slurmd needs (a bare sysfs has no /sys/fs/cgroup)
mnt rbind /sys "$R/sys"
mnt bind /dev "$R/dev"
mnt bind /dev/pts "$R/dev/pts"
mnt tmpfs tmpfs "$R/dev/shm"
chmod 1777 "$R/dev/shm"
H=$(hostname)
printf '127.0.0.1\tlocalhost\n127.0.1.1\t%s\n::1\tlocalhost ip6-localhost ip6-loopback\n' "$H" >"$R/etc/hosts"
echo "$H" >"$R/etc/hostname"
rm -f "$R/etc/resolv.conf"
cp -L /etc/resolv.conf "$R/etc/resolv.conf"
# The host's own certificate authorities (a network that inspects TLS has its own, and the
# machine trusts it): installed in the root as an administrator would, so that npm reaches its
# registry from there as from the host (Node.js reads its extra authorities from
# NODE_EXTRA_CA_CERTS, which every command in the root then gets).
ROOT_ENV=""
if ls /usr/local/share/ca-certificates/*.crt >/dev/null 2>&1; then
    mkdir -p "$R/usr/local/share/ca-certificates"
    cp /usr/local/share/ca-certificates/*.crt "$R/usr/local/share/ca-certificates/"
    chroot "$R" /usr/sbin/update-ca-certificates >"$LOG/ca.log" 2>&1 ||
        { cat "$LOG/ca.log"; die "update-ca-certificates failed in the root"; }
    ROOT_ENV="NODE_EXTRA_CA_CERTS=/etc/ssl/certs/ca-certificates.crt"
fi
# A chroot has no init: the services that packages start on a real machine (munge, slurm)
# stay stopped here, as policy-rc.d asks; the tests start their own.
printf '#!/bin/sh\nexit 101\n' >"$R/usr/sbin/policy-rc.d"
chmod 755 "$R/usr/sbin/policy-rc.d"

git clone -q --no-local --no-checkout "$SRC" "$R/opt/velum"
git -C "$R/opt/velum" -c advice.detachedHead=false checkout -q "$REV"

# 4. make run, the first command on the new machine
t_run0=$(now)
(in_root "make run VELUMD_ARGS='--listen 127.0.0.1:0'" 2>&1 | stamp >"$LOG/make-run.log") &
RUNPID=$!
ADDR_FILE=$R/opt/velum/var/velumd.addr
while [ ! -s "$ADDR_FILE" ]; do
    if ! kill -0 "$RUNPID" 2>/dev/null; then
        tail -n 40 "$LOG/make-run.log"
        die "make run ended before velumd listened"
    fi
    [ $(($(now) - t_run0)) -lt 3600 ] || die "make run: velumd not listening after an hour"
    sleep 1
done
t_ready=$(now)
t_build0=$(awk '$2 ~ /^(cc|sh|ar)$/ && ($3 ~ /^-/ || $3 ~ /config\/embed.sh/ || $3 == "rcs") {print $1; exit}' \
    "$LOG/make-run.log")
[ -n "$t_build0" ] || die "no compiler line in the make run log"
t_pkg=$((t_build0 - t_run0))
t_build=$((t_ready - t_build0))
echo "fresh: make run: service packages ${t_pkg} s, build ${t_build} s, velumd on $(cat "$ADDR_FILE")"

# the round trip, with the root's own curl and h5dump (the service group installed them)
t_rt0=$(now)
in_root "sh tests/fresh/round_trip.sh $EXAMPLE" >"$LOG/round-trip.log" 2>&1 ||
    { cat "$LOG/round-trip.log"; die "the curl round trip failed"; }
cat "$LOG/round-trip.log"
t_rt=$(($(now) - t_rt0))
for p in $(root_pids); do
    [ "$(cat "/proc/$p/comm" 2>/dev/null)" = velumd ] && kill -TERM "$p"
done
wait "$RUNPID" || die "make run (velumd) did not exit cleanly after SIGTERM"
RUNPID=""
echo "fresh: velumd stopped"

# 5. make test, under CI=true
t_test0=$(now)
{ IN_ROOT_ENV=CI=true in_root "make test" 2>&1; echo "$?" >"$LOG/make-test.rc"; } |
    stamp >"$LOG/make-test.log"
t_test=$(($(now) - t_test0))
sed 's/^[0-9]* //' "$LOG/make-test.log" | grep -E '^(PASS|FAIL|SKIP|failed:|[0-9]+ passed)' || true
t_first=$(awk '$2 ~ /^(PASS|FAIL|SKIP)$/ {print $1; exit}' "$LOG/make-test.log")
summary=$(sed -n 's/^[0-9]* \([0-9]* passed, [0-9]* failed.*\)$/\1/p' "$LOG/make-test.log" | tail -n 1)
cat <<EOF
fresh: timings (s) on $(nproc) cores: root ${t_root}, make run ${t_pkg} packages + ${t_build} build,
fresh:   round trip ${t_rt}, make test ${t_test} (${t_first:+$((t_first - t_test0)) packages and build + $(($(now) - t_first)) tests}), total $(($(now) - t0))
EOF
[ -n "$summary" ] || { tail -n 40 "$LOG/make-test.log"; die "make test printed no summary"; }
case $summary in
    *" 0 failed") ;;
    *)  # each failure with the tail of its log, as tests/run.sh printed it
        sed -n 's/^[0-9]* //; /^FAIL /,/^\(PASS\|SKIP\) /p' "$LOG/make-test.log" | grep -v '^PASS '
        cp -r "$R/opt/velum/build/test-logs" "$LOG/" 2>/dev/null
        die "make test: $summary (the tests' logs: $LOG/test-logs)" ;;
esac
[ "$(cat "$LOG/make-test.rc")" = 0 ] || die "make test exited $(cat "$LOG/make-test.rc")"
! grep -q '^[0-9]* SKIP ' "$LOG/make-test.log" || die "make test skipped a test"
echo "fresh: PASS ($summary, 0 skipped)"
