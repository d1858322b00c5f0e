#!/usr/bin/env bash
# A single-node Slurm cluster on localhost for tests: munged, slurmctld and slurmd as root.
#
#   tests/slurm/cluster.sh start STATE_DIR   starts it; prints the SLURM_CONF to export
#   tests/slurm/cluster.sh stop  STATE_DIR   stops it by process id
#
# Fails clearly (exit 1, with the daemons' logs) if the node does not come up within 60 s.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
cmd=${1:?usage: cluster.sh start|stop STATE_DIR}
state=$(mkdir -p "${2:?usage: cluster.sh start|stop STATE_DIR}" && cd "$2" && pwd)
conf=$state/slurm.conf

stop_pid() {  # stop_pid PIDFILE NAME
  local f=$1 name=$2 pid
  [[ -s $f ]] || return 0
  pid=$(cat "$f")
  if kill -0 "$pid" 2>/dev/null; then
    kill "$pid" 2>/dev/null || true
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
    echo "cluster: stopped $name ($pid)"
  fi
  rm -f "$f"
}

case $cmd in
  start)
    command -v slurmctld >/dev/null || { echo "cluster: slurm-wlm is not installed (scripts/install-deps.sh --with-slurm)" >&2; exit 1; }
    mkdir -p "$state/ctld" "$state/d" "$state/munge"
    host=$(hostname -s)
    cpus=$(nproc)
    mem=$(( $(awk '/MemTotal/{print $2}' /proc/meminfo) / 1024 - 512 ))
    sed -e "s|@HOST@|$host|g" -e "s|@STATE@|$state|g" -e "s|@CPUS@|$cpus|g" -e "s|@MEM@|$mem|g" \
        -e "s|@CTLD_PORT@|${ILGM_SLURMCTLD_PORT:-16817}|g" -e "s|@D_PORT@|${ILGM_SLURMD_PORT:-16818}|g" \
        "$here/slurm.conf.in" > "$conf"
    # munge: a private key and socket so a system munged (if any) is left alone.
    if [[ ! -s $state/munge/munge.key ]]; then
      dd if=/dev/urandom of="$state/munge/munge.key" bs=1024 count=1 status=none
      chmod 400 "$state/munge/munge.key"
    fi
    chown -R root:root "$state/munge"; chmod 700 "$state/munge"
    munged --force --key-file="$state/munge/munge.key" --socket="$state/munge/munge.socket" \
           --pid-file="$state/munge/munged.pid" --log-file="$state/munge/munged.log" \
           --seed-file="$state/munge/munged.seed"
    export SLURM_CONF=$conf
    # slurm's munge plugin reads the socket from the conf
    echo "AuthInfo=socket=$state/munge/munge.socket" >> "$conf"
    slurmctld -f "$conf"
    slurmd -f "$conf"
    for i in $(seq 60); do
      if sinfo -h -o '%T' 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then
        echo "cluster: up after ${i}s (SLURM_CONF=$conf)"
        exit 0
      fi
      sleep 1
    done
    echo "cluster: the node did not come up within 60 s" >&2
    sinfo 2>&1 >&2 || true
    tail -n 30 "$state/slurmctld.log" "$state/slurmd.log" "$state/munge/munged.log" >&2 || true
    exit 1
    ;;
  stop)
    stop_pid "$state/slurmd.pid" slurmd
    stop_pid "$state/slurmctld.pid" slurmctld
    stop_pid "$state/munge/munged.pid" munged
    ;;
  *) echo "usage: cluster.sh start|stop STATE_DIR" >&2; exit 2 ;;
esac
