#!/usr/bin/env bash
# Stops what tests/slurm/start_cluster.sh STATE_DIR started (by the daemons' pid files) and
# removes the slurm.conf it wrote:
#   tests/slurm/stop_cluster.sh STATE_DIR
set -uo pipefail
state=$(realpath -m "$1")
for pidfile in "$state/slurmd.pid" "$state/slurmctld.pid" "$state/munged.pid"; do
    if [[ -s $pidfile ]]; then
        pid=$(cat "$pidfile")
        kill "$pid" 2> /dev/null
        # a minute at most: slurmctld saves its state first
        for _ in $(seq 60); do
            kill -0 "$pid" 2> /dev/null || break
            sleep 1
        done
    fi
done
marker="# written by psr-workbench tests/slurm/start_cluster.sh"
if grep -qxsF "$marker" /etc/slurm/slurm.conf; then
    rm /etc/slurm/slurm.conf
fi
