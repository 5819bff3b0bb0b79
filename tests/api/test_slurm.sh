#!/bin/sh
# SPDX-License-Identifier: MIT
# test_slurm.sh: velumd with executor = slurm against a real single-node Slurm.
#
# Installs nothing: it uses Debian's slurm-wlm and munge (config/packages/*.txt). It starts
# munged, slurmctld and slurmd on this host with a configuration generated into a temporary
# folder (the recipe of notes/service-anchors.md section 5: no systemd, proctrack/linuxproc,
# task/none, no accounting storage, so finished jobs are looked up with scontrol after sacct
# says accounting is disabled), on free ports, and stops them by PID at exit (after scancel of
# whatever is still queued). Through velumd it checks: submit -> Slurm job (sbatch --parsable,
# job name velum-<id>, generated slurm.sh), poll to succeeded and download result.h5 /
# report.json; spec -> Slurm limits (solver.threads -> --cpus-per-task, solver.timeout + margin
# -> --time, slurm_mem -> --mem); progress from the progress file; cancel of a running job
# (scancel -> canceled with the solver's report); a job canceled in Slurm from outside
# (failed / crashed); a job Slurm refuses (failed / system_error); and a daemon restart that
# re-attaches to a job Slurm is still running (same Slurm job id, attempt 1, succeeded).
# If Slurm cannot start here the test exits 77 with the reason as its last line.
. "$(dirname "$0")/lib.sh"

skip() {
    echo "skip: $*"
    exit 77
}
for tool in munged mungekey slurmctld slurmd sbatch squeue scancel scontrol sinfo; do
    command -v $tool >/dev/null 2>&1 ||
        skip "$tool is not installed (apt-get install slurm-wlm munge; see config/packages/*.txt)"
done
[ "$(id -u)" = 0 ] || skip "a private slurmd must run as root (this test runs as $(id -un))"
H=$(hostname -s 2>/dev/null)
[ -n "$H" ] && getent hosts "$H" >/dev/null 2>&1 || skip "host name '$H' does not resolve (slurmctld needs it)"

S=$TMP/slurm
slurm_stop() {
    if [ -n "${SLURM_CONF:-}" ] && [ -s "$S/slurmctld.pid" ]; then
        scancel --user="$(id -u)" >/dev/null 2>&1
        n=0
        while [ $n -lt 50 ] && [ -n "$(squeue -h -o %i 2>/dev/null)" ]; do
            n=$((n + 1))
            sleep 0.2
        done
    fi
    pids=""
    for f in slurmd.pid slurmctld.pid munge/munged.pid; do
        [ -s "$S/$f" ] && pids="$pids $(cat "$S/$f" 2>/dev/null)"
    done
    for p in $pids; do
        kill "$p" 2>/dev/null
    done
    n=0
    while [ $n -lt 50 ]; do
        alive=0
        for p in $pids; do
            # a daemonized process that exited stays a zombie here when init does not reap it
            st=$(sed 's/.*) //' "/proc/$p/stat" 2>/dev/null | cut -c1)
            [ -n "$st" ] && [ "$st" != Z ] && alive=1
        done
        [ $alive = 0 ] && break
        n=$((n + 1))
        sleep 0.1
    done
}
trap 'slurm_stop; cleanup' EXIT

# Two free TCP ports for slurmctld and slurmd.
PORTS=$(/usr/bin/python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(" ".join(str(x.getsockname()[1]) for x in s))
') || skip "cannot pick free ports"
CTLD_PORT=${PORTS% *}
SLURMD_PORT=${PORTS#* }

mkdir -p "$S/munge" "$S/state" "$S/spool" "$S/log"
chmod 711 "$S/munge"
mungekey --create --keyfile="$S/munge/munge.key" --force >/dev/null 2>&1 || skip "mungekey failed"
chmod 400 "$S/munge/munge.key"
munged --key-file="$S/munge/munge.key" --socket="$S/munge/munge.socket.2" \
    --pid-file="$S/munge/munged.pid" --log-file="$S/log/munged.log" \
    --seed-file="$S/munge/munged.seed" --force >/dev/null 2>&1 ||
    skip "munged did not start: $(tail -n 1 "$S/log/munged.log" 2>/dev/null)"
munge -S "$S/munge/munge.socket.2" -n 2>/dev/null | unmunge -S "$S/munge/munge.socket.2" >/dev/null 2>&1 ||
    skip "munge credentials do not round-trip"

# The node line as slurmd sees this machine, with a small RealMemory the test can promise.
NODE=$(slurmd -C 2>/dev/null | head -n 1)
case $NODE in NodeName=*) ;; *) skip "slurmd -C printed no node line" ;; esac
NCPU=$(echo "$NODE" | sed -n 's/.* CPUs=\([0-9]*\).*/\1/p')
NODE=$(echo "$NODE" | sed "s/^NodeName=[^ ]*/NodeName=$H NodeAddr=127.0.0.1/; s/RealMemory=[0-9]*/RealMemory=1000/")
cat >"$S/slurm.conf" <<CONF
ClusterName=velumtest
SlurmctldHost=$H
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$S/munge/munge.socket.2
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
StateSaveLocation=$S/state
SlurmdSpoolDir=$S/spool
SlurmctldPidFile=$S/slurmctld.pid
SlurmdPidFile=$S/slurmd.pid
SlurmctldLogFile=$S/log/slurmctld.log
SlurmdLogFile=$S/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
ReturnToService=2
KillWait=5
MinJobAge=300
$NODE State=UNKNOWN
PartitionName=debug Nodes=$H Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$S/slurm.conf"
slurmctld -f "$S/slurm.conf" >/dev/null 2>&1 ||
    skip "slurmctld did not start: $(tail -n 1 "$S/log/slurmctld.log" 2>/dev/null)"
slurmd -f "$S/slurm.conf" >/dev/null 2>&1 ||
    skip "slurmd did not start: $(tail -n 1 "$S/log/slurmd.log" 2>/dev/null)"
n=0
while [ "$(sinfo -h -o %t 2>/dev/null)" != idle ]; do
    n=$((n + 1))
    [ $n -gt 100 ] && skip "the node never became idle (sinfo: $(sinfo -h -o %t 2>&1 | head -n 1); slurmd: $(tail -n 1 "$S/log/slurmd.log" 2>/dev/null))"
    sleep 0.2
done
ok "single-node Slurm up ($H, $NCPU CPUs, ports $CTLD_PORT/$SLURMD_PORT)"

# The job folders live on "shared storage": DATA/jobs is a symbolic link to it, and the batch
# scripts must name the resolved path (what the nodes mount), not DATA's.
D=$TMP/d
SHARED=$TMP/shared/velum-jobs
mkdir -p "$SHARED" "$D"
ln -s "$SHARED" "$D/jobs"
cat >"$TMP/velumd.conf" <<CONF
executor = slurm
slurm_conf = $S/slurm.conf
slurm_partition = debug
slurm_mem = 200M
slurm_poll_interval = 0.5
slurm_time_margin = 300
progress_interval = 0.5
CONF
# SLURM_CONF is not needed by velumd (slurm_conf above); drop it to prove the key works.
env -u SLURM_CONF true 2>/dev/null && UNSET="env -u SLURM_CONF" || UNSET=""
start_slurm_daemon() {
    mkdir -p "$D"
    rm -f "$D/velumd.addr"
    $UNSET "$VELUMD" --config "$TMP/velumd.conf" --data "$D" --listen 127.0.0.1:0 \
        --solver "$SOLVE" >>"$D.log" 2>&1 &
    DPID=$!
    PIDS="$PIDS $DPID"
    i=0
    while [ ! -s "$D/velumd.addr" ]; do
        i=$((i + 1))
        if [ $i -gt 100 ] || ! kill -0 $DPID 2>/dev/null; then
            echo "velumd did not start:"
            cat "$D.log"
            exit 1
        fi
        sleep 0.1
    done
    ADDR=$(cat "$D/velumd.addr")
    BASE="http://$ADDR"
}
start_slurm_daemon
req GET /v1/service-info
check "service-info says executor slurm" [ "$(jf .executor)" = slurm ]
sfield() { scontrol -o show job "$1" 2>/dev/null | tr ' ' '\n' | sed -n "s|^$2=||p" | head -n 1; }
T0=$(date +%s)
section() { echo "---- $* (at $(($(date +%s) - T0)) s)"; }

section "submit, poll, download"
# --- 1. submit, poll, download --------------------------------------------------------------
jq '.solver.threads = 2 | .solver.timeout = 100' "$SPECS/quick.json" >"$TMP/quick2.json"
submit "$TMP/quick2.json"
expect "submit" 202
Q=$JOB
check "quick job succeeds in Slurm" wait_state "$Q" succeeded 60
req GET "/v1/jobs/$Q"
QS=$(jf .slurm_job_id)
check "job resource has the Slurm job id" expr "$QS" : '[0-9][0-9]*$' >/dev/null
check "exit code 0" [ "$(jf .exit.code)" = 0 ]
check "progress 1 at the end" [ "$(jf .progress.fraction)" = 1 ]
check "summary from report.json" [ "$(jf .summary.termination.reason)" = converged ]
check "Slurm job name velum-<id>" [ "$(sfield "$QS" JobName)" = "velum-$Q" ]
check "Slurm state COMPLETED" [ "$(sfield "$QS" JobState)" = COMPLETED ]
check "solver.threads 2 -> 2 CPUs per task" [ "$(sfield "$QS" CPUs/Task)" = 2 ]
check "solver.timeout 100 s + 300 s margin -> 7 min" [ "$(sfield "$QS" TimeLimit)" = 00:07:00 ]
check "slurm_mem -> 200M" [ "$(sfield "$QS" MinMemoryNode)" = 200M ]
check "partition from the config" [ "$(sfield "$QS" Partition)" = debug ]
check "priority 0 -> --nice=1000" [ "$(sfield "$QS" Nice)" = 1000 ]
req POST "/v1/jobs?priority=7" -H 'Content-Type: application/json' --data-binary "@$SPECS/quick.json"
expect "submit with priority 7" 202
QP=$(jf .id)
check "the priority-7 job succeeds in Slurm" wait_state "$QP" succeeded 60
check "priority 7 -> --nice=993" [ "$(sfield "$(job_field "$QP" .slurm_job_id)" Nice)" = 993 ]
check "Slurm ran it in the job folder on shared storage" [ "$(sfield "$QS" WorkDir)" = "$SHARED/$Q" ]
check "batch script in the job folder" [ -s "$D/jobs/$Q/slurm.sh" ]
check "batch script runs velum-solve with --progress-file" grep -q -- "--progress-file '$SHARED/$Q/progress.jsonl'" "$D/jobs/$Q/slurm.sh"
check "batch script passes --threads 2" grep -q -- "--threads 2 " "$D/jobs/$Q/slurm.sh"
check "batch script sets OMP_WAIT_POLICY=PASSIVE" grep -q "^OMP_WAIT_POLICY=PASSIVE$" "$D/jobs/$Q/slurm.sh"
check "no spec content in the batch script" sh -c "! grep -q neo_hookean '$D/jobs/$Q/slurm.sh'"
check "progress file written" [ -s "$D/jobs/$Q/progress.jsonl" ]
check "solver's exit status recorded" [ "$(cat "$D/jobs/$Q/exit_status")" = 0 ]
req GET "/v1/jobs/$Q/result"
expect "download result.h5" 200
cp "$TMP/body" "$TMP/q.h5"
check "result.h5 is HDF5" h5ls "$TMP/q.h5" >/dev/null
SHA=$(curl -s "$BASE/v1/jobs/$Q/files" | jq -r '.files[] | select(.name == "result.h5") | .sha256')
check "downloaded bytes match the listed sha256" [ "$(sha256sum "$TMP/q.h5" | cut -d' ' -f1)" = "$SHA" ]
req GET "/v1/jobs/$Q/report"
expect "download report.json" 200
check "report says 2 threads" [ "$(jf .threads)" = 2 ]
req GET "/v1/jobs/$Q/log"
expect "download log.txt" 200
check "log not empty" [ -s "$TMP/body" ]

grep -E "event=(job_submitted|slurm_job_ended|job_finished)" "$D.log"
section "progress and cancel"
# --- 2. progress and cancel of a running job ------------------------------------------------
submit "$SPECS/slow.json"
expect "submit slow job" 202
C=$JOB
check "slow job running" wait_state "$C" running 10
n=0
while [ $n -lt 150 ] && [ "$(job_field "$C" '.progress.step')" = 0 ]; do
    n=$((n + 1))
    sleep 0.1
done
req GET "/v1/jobs/$C"
CS=$(jf .slurm_job_id)
check "progress step > 0 from the progress file" [ "$(jf '.progress.step > 0')" = true ]
check "Slurm runs it" [ "$(squeue -h -j "$CS" -o %T 2>/dev/null)" = RUNNING ]
req POST "/v1/jobs/$C/cancel"
expect "cancel a running Slurm job" 202
check "state canceling" [ "$(jf .state)" = canceling ]
check "cancel finishes" wait_state "$C" canceled 20
req GET "/v1/jobs/$C"
check "Slurm state CANCELLED" [ "$(sfield "$CS" JobState)" = CANCELLED ]
check "the solver got SIGTERM and wrote its report" [ "$(jf .summary.termination.reason)" = canceled ]
check "solver exit 5" [ "$(jf .exit.code)" = 5 ]

section "canceled from outside"
# --- 3. canceled in Slurm from outside the daemon --------------------------------------------
submit "$SPECS/slow.json"
X=$JOB
check "second slow job running" wait_state "$X" running 10
n=0
XS=""
while [ $n -lt 100 ] && [ -z "$XS" -o "$XS" = null ]; do
    XS=$(job_field "$X" .slurm_job_id)
    n=$((n + 1))
    sleep 0.1
done
scancel "$XS"
check "scancel from outside -> failed" wait_state "$X" failed 20
check "failure.kind crashed" [ "$(job_field "$X" .failure.kind)" = crashed ]
check "detail names Slurm" sh -c "curl -s '$BASE/v1/jobs/$X' | jq -r .failure.detail | grep -q 'canceled in Slurm from outside'"

# --- 4. a job Slurm refuses: a second daemon configured with a partition that does not exist --
section "sbatch refusal"
sed 's/^slurm_partition = debug$/slurm_partition = nosuch/' "$TMP/velumd.conf" >"$TMP/bad.conf"
mkdir -p "$TMP/d2"
$UNSET "$VELUMD" --config "$TMP/bad.conf" --data "$TMP/d2" --listen 127.0.0.1:0 --solver "$SOLVE" \
    >>"$TMP/d2.log" 2>&1 &
D2PID=$!
PIDS="$PIDS $D2PID"
n=0
while [ ! -s "$TMP/d2/velumd.addr" ] && [ $n -lt 100 ]; do
    n=$((n + 1))
    sleep 0.1
done
B2=http://$(cat "$TMP/d2/velumd.addr")
R=$(curl -s -H 'Content-Type: application/json' --data-binary "@$SPECS/quick.json" "$B2/v1/jobs" | jq -r .id)
n=0
while [ $n -lt 100 ] && [ "$(curl -s "$B2/v1/jobs/$R" | jq -r .state)" != failed ]; do
    n=$((n + 1))
    sleep 0.1
done
curl -s "$B2/v1/jobs/$R" >"$TMP/r.json"
check "sbatch refuses partition nosuch -> failed" [ "$(jq -r .state "$TMP/r.json")" = failed ]
check "failure.kind system_error" [ "$(jq -r .failure.kind "$TMP/r.json")" = system_error ]
check "detail carries sbatch's message" sh -c "jq -r .failure.detail '$TMP/r.json' | grep -q 'Slurm refused the job: sbatch: error:.*partition'"
kill -TERM $D2PID
wait $D2PID

section "restart and re-attach"
# --- 5. restart: re-attach to a job Slurm still runs ------------------------------------------
submit "$SPECS/medium.json"
M=$JOB
n=0
MS=""
while [ $n -lt 100 ]; do
    MS=$(job_field "$M" .slurm_job_id)
    [ -n "$MS" ] && [ "$MS" != null ] && [ "$(squeue -h -j "$MS" -o %T 2>/dev/null)" = RUNNING ] && break
    n=$((n + 1))
    sleep 0.1
done
check "medium job running in Slurm" [ "$(squeue -h -j "$MS" -o %T 2>/dev/null)" = RUNNING ]
stop_daemon
check "daemon drained with status 0" [ "$STOP_RC" = 0 ]
check "Slurm keeps running the job while velumd is down" [ "$(squeue -h -j "$MS" -o %T 2>/dev/null)" = RUNNING ]
start_slurm_daemon
check "restarted daemon logs the re-attach" grep -q "event=slurm_reattached id=$M slurm_job=$MS" "$D.log"
check "re-attached job finishes" wait_state "$M" succeeded 60
req GET "/v1/jobs/$M"
check "same Slurm job id after restart" [ "$(jf .slurm_job_id)" = "$MS" ]
check "attempt still 1 (not requeued)" [ "$(jf .attempt)" = 1 ]
check "one Slurm job for it (velum-$M)" [ "$(scontrol -o show job 2>/dev/null | grep -c "JobName=velum-$M ")" = 1 ]
req GET "/v1/jobs/$M/result"
expect "download the re-attached job's result" 200
req GET /metrics
check "metrics count the started jobs" grep -q '^velum_jobs_started_total' "$TMP/body"
stop_daemon
check "second daemon stops cleanly" [ "$STOP_RC" = 0 ]
section "done"
finish
