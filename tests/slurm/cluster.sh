#!/usr/bin/env bash
# A one-node Slurm cluster on this machine for the tests (tests/slurm): munged,
# slurmctld and slurmd started from Debian's munge and slurm-wlm with a configuration
# written here, everything under DIR, loopback only, and nothing that needs cgroups,
# systemd or accounting (proctrack/linuxproc, task/none).
#   cluster.sh start DIR   starts the daemons, waits until the node is idle; writes
#                          DIR/env (SLURM_CONF=...) for the clients
#   cluster.sh stop DIR    stops the daemons this script started (their pid files)
# On failure `start` prints the daemons' logs and exits 1.
set -euo pipefail
cmd="${1:?usage: cluster.sh start|stop DIR}"
dir="${2:?usage: cluster.sh start|stop DIR}"

logs() {
  for f in "$dir"/log/*.log; do
    [ -f "$f" ] || continue
    echo "---- $f (last 40 lines)"
    tail -n 40 "$f"
  done
}
fail() {
  echo "cluster: $*" >&2
  logs >&2
  exit 1
}

stop_pid() {
  local file="$1"
  [ -f "$file" ] || return 0
  local pid
  pid="$(cat "$file")"
  if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then
    kill "$pid" 2>/dev/null || true
    for _ in $(seq 50); do
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.1
    done
    kill -9 "$pid" 2>/dev/null || true
  fi
  rm -f "$file"
}

free_port() {
  local port
  while :; do
    port=$((20000 + RANDOM % 20000))
    if ! (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null; then
      echo "$port"
      return
    fi
  done
}

case "$cmd" in
start)
  for exe in munged slurmctld slurmd sbatch squeue sinfo scontrol; do
    command -v "$exe" >/dev/null || PATH="$PATH:/usr/sbin:/sbin" command -v "$exe" >/dev/null ||
      fail "$exe not found: install Debian's slurm-wlm and munge (tools/setup.sh does)"
  done
  export PATH="$PATH:/usr/sbin:/sbin"
  mkdir -p "$dir"/munge "$dir"/state "$dir"/spool "$dir"/log
  chmod 700 "$dir" "$dir"/munge
  # munged: its own key, socket and files; --force because the test's folders live under
  # a world-writable /tmp.
  head -c 1024 /dev/urandom >"$dir/munge/munge.key"
  chmod 400 "$dir/munge/munge.key"
  munged --force --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.socket" \
    --pid-file="$dir/munge/munged.pid" --log-file="$dir/log/munged.log" \
    --seed-file="$dir/munge/munged.seed" || fail "munged did not start"
  for _ in $(seq 50); do [ -S "$dir/munge/munge.socket" ] && break; sleep 0.1; done
  [ -S "$dir/munge/munge.socket" ] || fail "munged made no socket"

  node="$(slurmd -C | sed -n 's/^NodeName=\([^ ]*\).*/\1/p')"
  # The real CPU count and layout of this machine (a node that claims more or fewer is
  # drained); its memory as slurmd measures it.
  hw="$(slurmd -C | sed -n 's/^NodeName=[^ ]* //p' | head -n 1)"
  [ -n "$node" ] && [ -n "$hw" ] || fail "slurmd -C printed no node line"
  cat >"$dir/slurm.conf" <<CONF
ClusterName=bendraytest
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$(free_port)
SlurmdPort=$(free_port)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
MinJobAge=300
SlurmdTimeout=60
NodeName=$node NodeAddr=127.0.0.1 NodeHostname=$node $hw State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
  echo "SLURM_CONF=$dir/slurm.conf" >"$dir/env"
  export SLURM_CONF="$dir/slurm.conf"
  slurmctld -f "$SLURM_CONF" -i || fail "slurmctld did not start"
  slurmd -f "$SLURM_CONF" -N "$node" || fail "slurmd did not start"
  for _ in $(seq 150); do
    state="$(sinfo -h -o %T 2>/dev/null | head -n 1 || true)"
    [ "$state" = "idle" ] && exit 0
    sleep 0.2
  done
  fail "the node is not idle after 30 s (sinfo says '${state:-nothing}')"
  ;;
stop)
  export PATH="$PATH:/usr/sbin:/sbin"
  stop_pid "$dir/slurmd.pid"
  stop_pid "$dir/slurmctld.pid"
  stop_pid "$dir/munge/munged.pid"
  ;;
logs)
  logs
  ;;
*)
  echo "usage: cluster.sh start|stop|logs DIR" >&2
  exit 2
  ;;
esac
