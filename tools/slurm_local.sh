#!/usr/bin/env bash
# A single-node Slurm cluster on this machine, from Debian's slurm-wlm and munge (no systemd, no
# accounting database), for the tests of `gx-study run --slurm` (tests/cli/study_slurm.sh).
#   tools/slurm_local.sh start    # installs the packages when missing (apt-get), writes the
#                                 # configuration into $GX_SLURM_DIR (default /tmp/gx-slurm),
#                                 # starts munged, slurmctld and slurmd; waits until the node is idle
#   tools/slurm_local.sh stop     # stops the three daemons
#   tools/slurm_local.sh status   # sinfo
# Needs root (the daemons, the munge key). The node has every core and 90 % of the memory.
set -euo pipefail
dir=${GX_SLURM_DIR:-/tmp/gx-slurm}
cmd=${1:-status}

need_packages() {
  local missing=()
  for p in slurm-wlm munge; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    echo "slurm_local: installing ${missing[*]}" >&2
    DEBIAN_FRONTEND=noninteractive apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  fi
}

start_munge() {
  install -d -o munge -g munge -m 0700 /etc/munge /var/lib/munge /var/log/munge
  install -d -o munge -g munge -m 0755 /run/munge
  if [ ! -s /etc/munge/munge.key ]; then
    dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key status=none
  fi
  chown munge:munge /etc/munge/munge.key
  chmod 0400 /etc/munge/munge.key
  if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
    runuser -u munge -- /usr/sbin/munged
    for _ in $(seq 50); do munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.1; done
  fi
  munge -n | unmunge >/dev/null || { echo "slurm_local: munged does not answer" >&2; exit 1; }
}

write_config() {
  local host cpus mem
  host=$(hostname)
  cpus=$(nproc)
  mem=$(awk '/MemTotal/ {printf "%d", $2 / 1024 * 0.9}' /proc/meminfo)
  mkdir -p "$dir/state" "$dir/spool" "$dir/log"
  cat > "$dir/slurm.conf" <<CONF
ClusterName=gxlocal
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
ReturnToService=2
MinJobAge=600
KillWait=30
SlurmctldTimeout=30
SlurmdTimeout=60
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=gx Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
  mkdir -p /etc/slurm
  # Never replace a configuration this script did not write (a real cluster's).
  if [ -e /etc/slurm/slurm.conf ] && [ "$(readlink /etc/slurm/slurm.conf)" != "$dir/slurm.conf" ]; then
    echo "slurm_local: /etc/slurm/slurm.conf exists and is not ours; not touching it" >&2
    exit 1
  fi
  ln -sf "$dir/slurm.conf" /etc/slurm/slurm.conf
}

case "$cmd" in
  start)
    [ "$(id -u)" -eq 0 ] || { echo "slurm_local: needs root" >&2; exit 1; }
    need_packages
    start_munge
    write_config
    # Ours (their pid files) are restarted so that they read this configuration.
    for d in slurmctld slurmd; do
      pid=$(cat "$dir/$d.pid" 2>/dev/null || true)
      if [ -n "$pid" ] && kill "$pid" 2>/dev/null; then
        for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      fi
    done
    /usr/sbin/slurmctld
    /usr/sbin/slurmd
    for _ in $(seq 60); do
      state=$(sinfo -h -o %T 2>/dev/null | head -n 1 || true)
      case "$state" in idle|mixed|allocated) break ;; esac
      scontrol update nodename="$(hostname)" state=resume >/dev/null 2>&1 || true
      sleep 1
    done
    sinfo -h -o %T | grep -Eq 'idle|mixed|allocated' || { echo "slurm_local: node not ready ($(sinfo -h -o %T))" >&2; exit 1; }
    echo "slurm_local: up ($(hostname), $(nproc) CPUs, partition gx)" >&2
    ;;
  stop)
    for d in slurmd slurmctld; do
      [ -s "$dir/$d.pid" ] && kill "$(cat "$dir/$d.pid")" 2>/dev/null || true
    done
    ;;
  status)
    sinfo
    ;;
  *)
    echo "usage: tools/slurm_local.sh start|stop|status" >&2
    exit 2
    ;;
esac
