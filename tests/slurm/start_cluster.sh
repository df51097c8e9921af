#!/usr/bin/env bash
# A one-node Slurm cluster on localhost for tests/workflow/test_slurm.py (Debian's slurmctld, slurmd and
# munge, as root; no systemd, no cgroups, no slurmdbd):
#   tests/slurm/start_cluster.sh STATE_DIR PARTITION
# writes /etc/slurm/slurm.conf (the path every Slurm command reads: the executor strips
# SLURM_CONF from the srun inside each job), starts munged, slurmctld and slurmd and waits until
# the node is idle (exit status 2: a slurm.conf of the machine's own, left alone).
# tests/slurm/stop_cluster.sh STATE_DIR stops them.
set -euo pipefail
state=$(realpath -m "$1")
partition=$2
conf=/etc/slurm/slurm.conf
marker="# written by psr-workbench tests/slurm/start_cluster.sh"
if [[ -e $conf ]] && ! grep -qxF "$marker" "$conf"; then
    echo "$conf exists and is not this script's: refusing to overwrite it" >&2
    exit 2
fi
mkdir -p "$state/ctld" "$state/d"

# the node as slurmd sees it (CPUs, sockets, cores, RealMemory), on the loopback address
node=$(slurmd -C | head -n 1)
name=$(sed -E 's/^NodeName=([^ ]+).*/\1/' <<< "$node")
cat > "$conf" << CONF
$marker
ClusterName=psr-ci
SlurmctldHost=$name(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/d
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=$state/slurmctld.log
SlurmdLogFile=$state/slurmd.log
ReturnToService=2
# no cgroups in a container without systemd: processes tracked by their parent ids
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
# cores and memory are consumable: a job gets its --mem and --cpus-per-task
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
# --mem enforced without cgroups: each step's RSS is sampled every second and a step over the
# job's memory is killed ("exceeded memory limit" in the job's log; the job FAILED)
JobAcctGatherType=jobacct_gather/linux
JobAcctGatherFrequency=task=1
JobAcctGatherParams=OverMemoryKill
# no accounting database: finished jobs stay in squeue for an hour, which the executor's
# status_command squeue reads
AccountingStorageType=accounting_storage/none
MinJobAge=3600
$node NodeAddr=127.0.0.1
PartitionName=$partition Nodes=$name Default=NO MaxTime=INFINITE State=UP
CONF

# munge: the key that Debian's postinst created, else a new one
if [[ ! -s /etc/munge/munge.key ]]; then
    mungekey --create --keyfile=/etc/munge/munge.key
    chown munge:munge /etc/munge/munge.key
fi
# a munged that runs already is left alone (stop_cluster.sh stops only the one started here)
if ! munge --no-input > /dev/null 2>&1; then
    install -d -o munge -g munge -m 0755 /run/munge
    runuser -u munge -- /usr/sbin/munged
    cp /run/munge/munged.pid "$state/munged.pid"
fi
slurmctld
slurmd

# the node, idle in the partition (a minute at most)
for _ in $(seq 60); do
    if [[ $(sinfo --noheader --partition "$partition" --format %t 2> /dev/null) == idle ]]; then
        exit 0
    fi
    sleep 1
done
echo "the node did not become idle; see $state/slurmctld.log and $state/slurmd.log" >&2
sinfo >&2 || true
exit 1
