#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, for the tests and for trying docs/scaling.md:
#
#   tests/slurm/cluster.sh start   # munged, slurmctld and slurmd; waits until the node is idle
#   tests/slurm/cluster.sh stop    # stops the daemons this script started, by pid
#
# Needs root and Debian's packages (`apt-get install -y slurm-wlm munge`). The munge key goes to
# munge's default key file (1024 random bytes, owned by munge, mode 400) unless a munged is
# already running; slurm.conf goes to Slurm's configuration directory; state, spool, logs and
# pid files to $HOMIE_SLURM_STATE (default /tmp/homie-slurm). Each daemon's pid is written to
# $HOMIE_SLURM_STATE/pids, one per line, for `stop`.
set -euo pipefail

state=${HOMIE_SLURM_STATE:-/tmp/homie-slurm}
conf_dir=/etc/slurm

start_munge() {
    if pgrep -x munged >/dev/null; then
        return
    fi
    install -d -o munge -g munge -m 700 /etc/munge /var/lib/munge /var/log/munge
    install -d -o munge -g munge -m 755 /run/munge
    dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
    chown munge:munge /etc/munge/munge.key
    chmod 400 /etc/munge/munge.key
    runuser -u munge -- munged
    record_pid /run/munge/munged.pid
}

write_conf() {
    local host cpus memory
    host=$(hostname)
    cpus=$(nproc)
    # Leave a quarter of the memory to the machine itself.
    memory=$(awk '/MemTotal/ { print int($2 / 1024 * 3 / 4) }' /proc/meminfo)
    mkdir -p "$conf_dir"
    cat >"$conf_dir/slurm.conf" <<CONF
ClusterName=homie
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
StateSaveLocation=$state/state
SlurmdSpoolDir=$state/spool
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=$state/slurmctld.log
SlurmdLogFile=$state/slurmd.log
NodeName=$host CPUs=$cpus RealMemory=$memory State=UNKNOWN
PartitionName=main Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
}

# Waits for a daemon's pid file, then records the pid.
record_pid() {
    for _ in $(seq 1 100); do
        if [ -s "$1" ]; then
            cat "$1" >>"$state/pids"
            return
        fi
        sleep 0.1
    done
    echo "cluster.sh: no pid file $1; see $state/*.log" >&2
    exit 1
}

wait_idle() {
    for _ in $(seq 1 150); do
        if sinfo -h -o %T 2>/dev/null | grep -qx idle; then
            return
        fi
        sleep 0.2
    done
    echo "cluster.sh: the node never became idle; see $state/*.log" >&2
    exit 1
}

case "${1:-}" in
start)
    mkdir -p "$state/state" "$state/spool"
    : >"$state/pids"
    start_munge
    write_conf
    slurmctld
    record_pid "$state/slurmctld.pid"
    slurmd
    record_pid "$state/slurmd.pid"
    wait_idle
    ;;
stop)
    if [ -f "$state/pids" ]; then
        while read -r pid; do
            kill "$pid" 2>/dev/null || true
        done <"$state/pids"
        while read -r pid; do
            for _ in $(seq 1 50); do
                kill -0 "$pid" 2>/dev/null || break
                sleep 0.1
            done
            kill -9 "$pid" 2>/dev/null || true
        done <"$state/pids"
        rm -f "$state/pids"
    fi
    ;;
*)
    echo "usage: $0 start|stop" >&2
    exit 2
    ;;
esac
