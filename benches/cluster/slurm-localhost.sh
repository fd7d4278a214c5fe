#!/usr/bin/env bash
# A single-node Slurm on this machine (Debian's slurm-wlm and munge): munged, slurmctld and
# slurmd on localhost, one partition of this machine's CPUs — enough to submit table2.sbatch
# as a real job array. Run as root; `--stop` stops the daemons.
#   apt-get install -y slurm-wlm munge      # Debian 12: Slurm 22.05
#   bash benches/cluster/slurm-localhost.sh
set -euo pipefail
if [ "${1:-}" = "--stop" ]; then
    pkill -x slurmd || true; pkill -x slurmctld || true; pkill -x munged || true
    exit 0
fi
[ "$(id -u)" = 0 ] || { echo "run as root (it writes /etc/slurm and starts daemons)"; exit 1; }
for tool in munged slurmctld slurmd sbatch; do
    command -v "$tool" >/dev/null || { echo "$tool is missing: apt-get install -y slurm-wlm munge"; exit 1; }
done
host=$(hostname -s)
cpus=$(nproc)
mem=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 1024 ))
mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm /run/munge /var/lib/munge /var/log/munge
cat > /etc/slurm/slurm.conf <<CONF
ClusterName=magnets
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
# no cgroup.conf: Slurm 22.05 autodetects the cgroup plugin (`CgroupPlugin=disabled` is 23.02's);
# proctrack/linuxproc and task/none keep jobs out of cgroups
rm -f /etc/slurm/cgroup.conf
# munge: a key if there is none, then the daemon
[ -s /etc/munge/munge.key ] || dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key status=none
chown -R munge:munge /etc/munge /run/munge /var/lib/munge /var/log/munge 2>/dev/null || true
chmod 0400 /etc/munge/munge.key
pgrep -x munged >/dev/null || su -s /bin/sh munge -c "/usr/sbin/munged" || /usr/sbin/munged --force
pgrep -x slurmctld >/dev/null || slurmctld
pgrep -x slurmd >/dev/null || slurmd
for _ in $(seq 30); do
    sinfo -h -o %T 2>/dev/null | grep -qE "idle|mixed|alloc" && break
    sleep 1
done
sinfo
