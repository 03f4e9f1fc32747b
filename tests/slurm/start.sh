#!/usr/bin/env bash
# Starts a single-node Slurm on this machine for the tests: munged, slurmctld and slurmd on
# a minimal slurm.conf in the folder $1 (created). Debian's slurm-wlm and munge must be
# installed (`cargo xtask test` installs them as root). Prints `SLURM_CONF=...` on success; the
# daemons' pids are in $1/*.pid, and tests/slurm/stop.sh $1 stops them.
# Exit 3: Slurm is not installed or cannot be started here (the tests then skip, saying why).
set -euo pipefail
dir=$(realpath -m "$1")
mkdir -p "$dir/state" "$dir/spool"

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    # `cargo xtask test` installs them before the tests (xtask/src/setup.rs).
    echo "slurm-wlm and munge are not installed (cargo xtask test installs them as root on Debian)" >&2
    exit 3
fi
if [ "$(id -u)" != 0 ]; then
    echo "starting munged and slurmd needs root" >&2
    exit 3
fi

# munged runs as user munge and needs its socket folder owned by it.
mkdir -p /run/munge
chown munge:munge /run/munge
if [ ! -s /etc/munge/munge.key ]; then
    mungekey --create >/dev/null 2>&1 || dd if=/dev/urandom of=/etc/munge/munge.key bs=1 count=128 2>/dev/null
    chown munge:munge /etc/munge/munge.key
    chmod 600 /etc/munge/munge.key
fi
if ! runuser -u munge -- munge -n >/dev/null 2>&1 </dev/null; then
    runuser -u munge -- /usr/sbin/munged --pid-file="/run/munge/test-munged.pid"
    cp /run/munge/test-munged.pid "$dir/munged.pid"
fi

cpus=$(nproc)
cat >"$dir/slurm.conf" <<CONF
ClusterName=composer-test
SlurmctldHost=localhost
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=1
MpiDefault=none
ReturnToService=2
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
MinJobAge=300
NodeName=localhost CPUs=$cpus State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF

export SLURM_CONF="$dir/slurm.conf"
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
# Wait until the node is up (at most 30 s).
for _ in $(seq 60); do
    if sinfo -h -o '%t' 2>/dev/null | grep -qE '^(idle|mix|alloc)'; then
        echo "SLURM_CONF=$SLURM_CONF"
        exit 0
    fi
    sleep 0.5
done
echo "slurm did not come up; see $dir/slurmctld.log and $dir/slurmd.log" >&2
exit 3
