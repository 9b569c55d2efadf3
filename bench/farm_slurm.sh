#!/usr/bin/env bash
# A real farm on this machine: a one-node Slurm cluster renders the Cornell box as a job array
# of 8 tiles and as 4 ranges of samples, merges each set of parts, and compares both with the
# render on one machine, byte for byte. Not part of CI (it installs and starts daemons).
#
#   bash bench/farm_slurm.sh [RESOLUTION] [SPP]      (defaults 256x256, 64)
#
# Installs Debian's slurm-wlm and munge if missing (as root, in a container without systemd:
# munged, slurmctld and slurmd are started directly, ProctrackType=proctrack/linuxproc,
# TaskPlugin=task/none) and stops them at the end.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
res="${1:-256x256}"
spp="${2:-64}"
work="$(mktemp -d /tmp/raydiant-farm.XXXXXX)"
bin="$root/target/release/raydiant"
(cd "$root" && cargo build --release -q -p raydiant-cli)

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm munge
fi

# the cluster: this machine as controller and its one node
host="$(hostname -s)"
cpus="$(nproc)"
mem="$(awk '/MemTotal/ { print int($2 / 1024 * 0.9) }' /proc/meminfo)"
conf=/etc/slurm/slurm.conf
mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm /run/munge
cat > "$conf" <<CONF
ClusterName=raydiant
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
ReturnToService=2
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=render Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
[ -f /etc/munge/munge.key ] || { mkdir -p /etc/munge; dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 2>/dev/null; }
chmod 400 /etc/munge/munge.key
chown -R munge:munge /etc/munge /run/munge /var/lib/munge /var/log/munge 2>/dev/null || true
stop() {
    pkill -x slurmd 2>/dev/null || true
    pkill -x slurmctld 2>/dev/null || true
    pkill -x munged 2>/dev/null || true
}
trap stop EXIT
stop
sleep 1
if id munge >/dev/null 2>&1; then
    su -s /bin/sh munge -c "munged --force"
else
    munged --force
fi
slurmctld
slurmd
for _ in $(seq 30); do sinfo -h -o %T 2>/dev/null | grep -Eq "idle|mixed" && break; sleep 1; done
sinfo

scene="$root/scenes/cornell-box.toml"
cd "$work"
# each job takes its share of the cores, as a farm's node would
wait_for() {
    while squeue -h -j "$1" 2>/dev/null | grep -q .; do sleep 1; done
    sacct -n -j "$1" -o State 2>/dev/null | grep -qv COMPLETED && { echo "job $1 failed"; exit 1; } || true
}

t0=$(date +%s.%N)
"$bin" render "$scene" --resolution "$res" --spp "$spp" -q -o single.png
t1=$(date +%s.%N)

mkdir -p tiles samples
t2=$(date +%s.%N)
job=$(sbatch --parsable --array=0-7 --cpus-per-task=1 -o "tiles/%a.log" \
    --wrap "$bin render $scene --resolution $res --spp $spp --threads 1 --tile auto/8 -o tiles/tile-\$SLURM_ARRAY_TASK_ID.exr")
wait_for "$job"
"$bin" merge tiles/tile-*.exr -o tiles.png
t3=$(date +%s.%N)

q=$((spp / 4))
job=$(sbatch --parsable --array=0-3 --cpus-per-task=1 -o "samples/%a.log" \
    --wrap "i=\$SLURM_ARRAY_TASK_ID; a=\$((i * $q)); b=\$(( i == 3 ? $spp : (i + 1) * $q )); $bin render $scene --resolution $res --spp $spp -q --threads 1 --samples \$a..\$b -o samples/part-\$i.exr")
wait_for "$job"
"$bin" merge samples/part-*.exr -o samples.png

# the split's own cost, without the scheduler's: the 8 tiles two at a time on this machine
t4=$(date +%s.%N)
seq 0 7 | xargs -P 2 -I{} "$bin" render "$scene" --resolution "$res" --spp "$spp" -q --threads 1 --tile {}/8 -o local-{}.exr
"$bin" merge local-*.exr -o local.png
t5=$(date +%s.%N)
cmp single.png local.png

cmp single.png tiles.png && echo "8 tiles merged: the same bytes as the single render"
cmp single.png samples.png && echo "4 sample ranges merged: the same bytes as the single render"
echo "$res at $spp spp: single render $(echo "$t1 - $t0" | bc) s on $cpus threads; 8 tiles on the cluster and merge $(echo "$t3 - $t2" | bc) s; 8 tiles 2 at a time here and merge $(echo "$t5 - $t4" | bc) s"
# each tile's render time, from the jobs' logs: the largest against the mean
grep -ho ', [0-9.]* s,' tiles/*.log | tr -d ', s' | awk '{ t[NR] = $1; s += $1; if ($1 > m) m = $1 } END { printf "tiles: %s s each on one thread, the slowest %.2fx the mean\n", s / NR, m / (s / NR) }' 
echo "parts in $work"
