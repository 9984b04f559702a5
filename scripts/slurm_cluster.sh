#!/usr/bin/env bash
# A single-node SLURM cluster on this machine, for testing the workflow's SLURM profile.
# Usage: bash scripts/slurm_cluster.sh start    # install (root + apt), configure, start, wait until idle
#        bash scripts/slurm_cluster.sh stop     # stop the daemons this script started
#        bash scripts/slurm_cluster.sh status   # sinfo of the running cluster
#
# Debian's slurm-wlm and munge; slurmctld and slurmd on this host, the node sized by `slurmd -C`
# (the machine's real CPU count and memory). Job accounting without slurmdbd: completed jobs go to
# a jobcomp/filetxt log that `sacct --completion` reads. Everything the script writes is under
# $REEBKIN_SLURM_DIR (default /var/tmp/reebkin-slurm) apart from /etc/slurm/slurm.conf, which it
# writes only when absent or its own, so a real cluster's configuration is never touched.
set -euo pipefail

state=${REEBKIN_SLURM_DIR:-/var/tmp/reebkin-slurm}
conf=/etc/slurm/slurm.conf
marker="# written by reebkin scripts/slurm_cluster.sh"
partition=${REEBKIN_SLURM_PARTITION:-debug}

say() { echo "slurm_cluster: $*" >&2; }

install_packages() {
    if command -v slurmctld >/dev/null && command -v slurmd >/dev/null && command -v munged >/dev/null \
        && command -v sacct >/dev/null; then
        return 0
    fi
    if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null; then
        say "slurmctld, slurmd and munged are missing; install them (Debian/Ubuntu: sudo apt-get install slurm-wlm munge) and run again"
        return 1
    fi
    say "installing slurm-wlm and munge from apt"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
}

write_config() {
    if [ -e "$conf" ] && ! grep -qF "$marker" "$conf"; then
        say "$conf exists and is not ours; use that cluster (or move the file away) instead"
        return 1
    fi
    local host node
    host=$(hostname -s)
    # `slurmd -C` prints this node as slurmd sees it: CPUs, sockets, cores, threads, RealMemory.
    node=$(slurmd -C | head -n 1)
    mkdir -p /etc/slurm "$state/ctld" "$state/d"
    cat >"$conf.tmp" <<EOF
$marker (a single-node test cluster; see that script)
ClusterName=reebkin
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
KillWait=10
MinJobAge=600
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/d
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=$state/slurmctld.log
SlurmdLogFile=$state/slurmd.log
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/linux
JobCompType=jobcomp/filetxt
JobCompLoc=$state/jobcomp.log
$node NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=$partition Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
    mv "$conf.tmp" "$conf"
}

start_munge() {
    if munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1; then
        return 0
    fi
    mkdir -p /run/munge /var/log/munge /var/lib/munge
    chown munge:munge /run/munge /var/log/munge /var/lib/munge
    chmod 0755 /run/munge
    [ -s /etc/munge/munge.key ] || { mungekey --create --keyfile=/etc/munge/munge.key; chown munge:munge /etc/munge/munge.key; }
    runuser -u munge -- /usr/sbin/munged
    touch "$state/munged.ours"
}

wait_idle() {
    local i
    for i in $(seq 1 60); do
        if sinfo -h -N -o "%t" 2>/dev/null | grep -qE '^(idle|mix|alloc)'; then
            return 0
        fi
        sleep 1
    done
    say "the node did not come up within 60 s; sinfo says:"
    sinfo -N -l >&2 || true
    tail -n 20 "$state/slurmctld.log" "$state/slurmd.log" >&2 || true
    return 1
}

start() {
    install_packages
    mkdir -p "$state"
    write_config
    start_munge
    if ! sinfo -h >/dev/null 2>&1; then
        /usr/sbin/slurmctld -i
    fi
    if ! { [ -s "$state/slurmd.pid" ] && kill -0 "$(cat "$state/slurmd.pid")" 2>/dev/null; }; then
        /usr/sbin/slurmd
    fi
    wait_idle
    say "cluster up: $(sinfo -h -o '%P %D nodes %c CPUs %m MB %t')"
}

stop_pid() {
    local file=$1 pid i
    [ -s "$file" ] || return 0
    pid=$(cat "$file")
    kill "$pid" 2>/dev/null || return 0
    for i in $(seq 1 20); do
        kill -0 "$pid" 2>/dev/null || return 0
        sleep 0.5
    done
    kill -9 "$pid" 2>/dev/null || true
}

stop() {
    if [ -e "$conf" ] && grep -qF "$marker" "$conf"; then
        scancel --user="$(id -un)" 2>/dev/null || true
    fi
    stop_pid "$state/slurmd.pid"
    stop_pid "$state/slurmctld.pid"
    if [ -e "$state/munged.ours" ]; then
        stop_pid /run/munge/munged.pid
        rm -f "$state/munged.ours"
    fi
    say "cluster stopped"
}

case "${1:-}" in
    start) start ;;
    stop) stop ;;
    status) sinfo -N -l ;;
    *) echo "usage: $0 start|stop|status" >&2; exit 2 ;;
esac
