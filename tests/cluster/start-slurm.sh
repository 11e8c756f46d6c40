#!/usr/bin/env bash
# Start a single-host SLURM cluster for the tests: munged, slurmctld and slurmd on this machine,
# one node "localhost" with this machine's CPUs and memory (from `slurmd -C`) in one default
# partition "compute" (the partition profiles/slurm asks for), no accounting database.
# Everything lives under DIR: slurm.conf, state, spool, logs, the munge key and socket, and
# DIR/env with the client settings (SLURM_CONF, PATH).
#
#   tests/cluster/start-slurm.sh DIR     # then: source DIR/env; sbatch ...; squeue
#   tests/cluster/stop-slurm.sh DIR      # cancels the jobs, stops the daemons by their PIDs
#
# The daemons' PIDs are appended to DIR/pids as they start, so stop-slurm.sh ends exactly the
# processes started here, also when this script fails half-way. The ports are free ones picked
# at start, so two clusters (two test runs) can run side by side.
set -euo pipefail

if [[ $# -ne 1 ]]; then
    echo "usage: $0 DIR" >&2
    exit 2
fi
for tool in munged slurmctld slurmd sinfo scontrol python3; do
    command -v "$tool" >/dev/null || {
        echo "$0: $tool not found (apt-get install slurmctld slurmd slurm-client munge)" >&2
        exit 1
    }
done

mkdir -p "$1"
dir=$(cd "$1" && pwd)
chmod 700 "$dir"
mkdir -p "$dir"/{state,spool,log,munge}
chmod 700 "$dir/munge"
conf=$dir/slurm.conf
: >"$dir/pids"

# Two free TCP ports on the loopback interface: slurmctld's and slurmd's.
read -r ctld_port slurmd_port < <(python3 -c '
import socket
socks = [socket.socket() for _ in range(2)]
for s in socks:
    s.bind(("127.0.0.1", 0))
print(*(s.getsockname()[1] for s in socks))
')

dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$dir/munge/munge.key"

# This machine's node line (CPUs, sockets, cores, threads, RealMemory), named localhost.
node=$(slurmd -C | head -n 1 | sed 's/^NodeName=[^ ]*/NodeName=localhost NodeHostname=localhost NodeAddr=127.0.0.1/')

cat >"$conf" <<EOF
# Single-host test cluster written by tests/cluster/start-slurm.sh.
ClusterName=gridshell-test
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
# No cgroups (containers), no accounting database: job status comes from squeue, which keeps
# finished jobs for MinJobAge seconds.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SwitchType=switch/none
MpiDefault=none
MailProg=/bin/true
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU_Memory
DefMemPerCPU=1000
SchedulerType=sched/backfill
MinJobAge=600
KillWait=5
ReturnToService=2
$node State=UNKNOWN
PartitionName=compute Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF

# Inside a job, snakemake's SLURM job step runs `srun` without the SLURM_* variables, so
# SLURM_CONF is lost there; a real cluster keeps slurm.conf where srun finds it by default.
# This cluster's srun (first on PATH) brings it back.
mkdir -p "$dir/bin"
cat >"$dir/bin/srun" <<EOF
#!/bin/sh
SLURM_CONF=$conf exec $(command -v srun) "\$@"
EOF
chmod +x "$dir/bin/srun"

cat >"$dir/env" <<EOF
export SLURM_CONF=$conf
export PATH=$dir/bin:\$PATH
EOF
export SLURM_CONF=$conf

# Each daemon runs in the foreground (-F/-D) in its own session, detached from this script's
# output, so $! is the daemon itself.
start() {
    local name=$1
    shift
    setsid "$@" </dev/null >"$dir/log/$name.out" 2>&1 &
    echo "$! $name" >>"$dir/pids"
}

start munged munged --foreground --force --key-file="$dir/munge/munge.key" \
    --socket="$dir/munge/munge.socket" --pid-file="$dir/munge/munged.pid" \
    --log-file="$dir/munge/munged.log" --seed-file="$dir/munge/munged.seed"
for _ in $(seq 50); do
    [[ -S $dir/munge/munge.socket ]] && break
    sleep 0.1
done
[[ -S $dir/munge/munge.socket ]] || {
    echo "$0: munged did not start, see $dir/log/munged.out" >&2
    exit 1
}

start slurmctld slurmctld -D -i -f "$conf"
start slurmd slurmd -D -N localhost -f "$conf"

# Ready when the node is idle (up to 60 s).
for _ in $(seq 120); do
    if [[ $(sinfo -h -n localhost -o %t 2>/dev/null) == idle ]]; then
        echo "SLURM up: SLURM_CONF=$conf, PIDs in $dir/pids"
        exit 0
    fi
    sleep 0.5
done
echo "$0: the node did not become idle; sinfo says: $(sinfo -N 2>&1)" >&2
tail -n 20 "$dir"/log/*.log "$dir"/log/*.out >&2 || true
exit 1
