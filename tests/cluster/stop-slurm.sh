#!/usr/bin/env bash
# Stop the test cluster that tests/cluster/start-slurm.sh started under DIR: cancel its jobs,
# end the daemons recorded in DIR/pids (TERM, then KILL after 15 s), then end any job process
# left over from this cluster (found by its SLURM_CONF, which names DIR). Exits 1 if a process
# survives.
#
#   tests/cluster/stop-slurm.sh DIR
set -uo pipefail

if [[ $# -ne 1 ]]; then
    echo "usage: $0 DIR" >&2
    exit 2
fi
dir=$(cd "$1" && pwd) || exit 1
conf=$dir/slurm.conf
# The caller may have exported SLURM_CONF; this script's processes must not carry it (see
# cluster_processes), so it runs again without it.
if [[ -n ${SLURM_CONF:-} ]]; then
    exec env -u SLURM_CONF bash "$0" "$@"
fi
slurm() { SLURM_CONF=$conf "$@"; }

alive() { kill -0 "$1" 2>/dev/null; }

# This script and its ancestors (the caller), never to be ended.
keep=" "
pid=$$
while [[ $pid -gt 1 ]]; do
    keep+="$pid "
    pid=$(awk '{print $4}' "/proc/$pid/stat" 2>/dev/null) || break
done

# Processes of this cluster's daemons, jobs and steps: they carry SLURM_CONF=$conf and are
# either SLURM's own (slurmstepd, slurmscriptd) or run in a job (SLURM_JOB_ID); a client that
# merely has SLURM_CONF set is not one of them.
cluster_processes() {
    local p env
    for p in /proc/[0-9]*; do
        [[ $keep == *" ${p#/proc/} "* ]] && continue
        env=$(tr '\0' '\n' 2>/dev/null <"$p/environ") || continue
        grep -qxF "SLURM_CONF=$conf" <<<"$env" || continue
        if grep -q "^SLURM_JOB_ID=" <<<"$env" || [[ $(cat "$p/comm" 2>/dev/null) == slurm* ]]; then
            echo "${p#/proc/}"
        fi
    done
}

# 1. Cancel every job while the controller is still up, and wait (up to 30 s) until none runs.
if [[ -s $dir/pids ]] && command -v scancel >/dev/null; then
    jobs=$(slurm squeue -h -o %i 2>/dev/null)
    if [[ -n $jobs ]]; then
        # shellcheck disable=SC2086
        slurm scancel $jobs 2>/dev/null
        for _ in $(seq 60); do
            [[ -z $(slurm squeue -h -t PD,R,CG,S -o %i 2>/dev/null) ]] && break
            sleep 0.5
        done
    fi
fi

# 2. The daemons, last started first.
if [[ -f $dir/pids ]]; then
    tac "$dir/pids" | while read -r pid name; do
        if alive "$pid"; then
            kill -TERM "$pid" 2>/dev/null
            for _ in $(seq 30); do
                alive "$pid" || break
                sleep 0.5
            done
            if alive "$pid"; then
                echo "$name ($pid) ignored TERM; killing it" >&2
                kill -KILL "$pid" 2>/dev/null
            fi
        fi
    done
fi

# 3. Leftover job processes of this cluster.
left=$(cluster_processes)
if [[ -n $left ]]; then
    echo "ending leftover job processes of this cluster: $left" >&2
    # shellcheck disable=SC2086
    kill -KILL $left 2>/dev/null
    sleep 0.5
fi
survivors=$(
    cluster_processes
    [[ -f $dir/pids ]] && while read -r pid _; do alive "$pid" && echo "$pid"; done <"$dir/pids"
)
if [[ -n $survivors ]]; then
    echo "still running: $survivors" >&2
    exit 1
fi
echo "SLURM under $dir stopped"
