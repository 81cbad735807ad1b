#!/usr/bin/env bash
# A single-node Slurm cluster on this Debian/Ubuntu machine, to try the Slurm path of the
# harness (hydra/launcher=submitit_slurm) without a real cluster; the tests use it too.
#
#   sudo benchmarks/slurm/local_cluster.sh up       # install if missing, configure, start, wait
#   sudo benchmarks/slurm/local_cluster.sh status   # daemons and node state
#   sudo benchmarks/slurm/local_cluster.sh down     # stop every daemon it started
#
# `up` installs slurm-wlm and munge with apt-get where they are missing, writes a minimal
# /etc/slurm/slurm.conf from the machine's own `slurmd -C` (one node, one partition `cpu`,
# auth/munge, proctrack/linuxproc, task/none, select/cons_tres, SlurmUser=root, no accounting),
# creates the munge key and the spool/log dirs, starts munged, slurmctld and slurmd, and waits
# until `sinfo` shows the node idle. It is idempotent (a running cluster is left as it is), and
# it never overwrites a slurm.conf it did not write. Every failure is one line
# `local_cluster.sh: error: ...` on stderr (a daemon that failed: its last log line), exit 1.
# Root is needed: the daemons run as root (SlurmUser=root) and the packages come from apt.
set -euo pipefail

CONF=/etc/slurm/slurm.conf
MARK="# written by vmsctl benchmarks/slurm/local_cluster.sh"
STATE=/var/lib/vmsctl-slurm        # slurmctld state and slurmd spool
LOGS=/var/log/vmsctl-slurm         # slurmctld.log, slurmd.log
RUN=/run/vmsctl-slurm              # pid files
MUNGE_RUN=/run/munge
MUNGE_KEY=/etc/munge/munge.key
MUNGE_LOG=/var/log/munge/munged.log
WAIT_S=${LOCAL_CLUSTER_WAIT_S:-60}

die() { echo "local_cluster.sh: error: $*" >&2; exit 1; }
say() { echo "local_cluster.sh: $*"; }
last_line() { [ -s "$1" ] && tail -n 1 "$1" || echo "(no log at $1)"; }

need_root() {
  [ "$(id -u)" -eq 0 ] || die "must run as root (the daemons run as root, SlurmUser=root; the packages come from apt-get): try sudo $0 $*"
}

installed() { command -v slurmctld slurmd sbatch sinfo munged >/dev/null 2>&1; }

install_packages() {
  installed && return 0
  command -v apt-get >/dev/null 2>&1 || die "slurm-wlm/munge are not installed and apt-get is unavailable (this script supports Debian/Ubuntu)"
  say "installing slurm-wlm and munge with apt-get"
  local log=/tmp/local_cluster.apt.log
  if ! { apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm munge; } >"$log" 2>&1; then
    die "apt-get install slurm-wlm munge failed (is a package mirror reachable?): $(last_line "$log")"
  fi
  installed || die "apt-get ran but slurmctld/slurmd/sbatch/munged are still not on PATH"
}

pid_alive() { [ -s "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }

node_name() { slurmd -C | sed -n 's/^NodeName=\([^ ]*\).*/\1/p'; }

write_conf() {
  if [ -e "$CONF" ] && ! grep -qF "$MARK" "$CONF"; then
    die "$CONF exists and was not written by this script; move it away to use the local cluster"
  fi
  local node host
  node=$(slurmd -C | head -n 1)   # NodeName=... CPUs=... RealMemory=... (this machine's own)
  [[ "$node" == NodeName=* ]] || die "slurmd -C did not describe this node: $node"
  host=$(node_name)
  mkdir -p "$(dirname "$CONF")"
  cat >"$CONF.tmp" <<EOF
$MARK
# A single-node cluster for trying the harness's Slurm path; no accounting (sacct has no data).
ClusterName=vmsctl-local
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
KillWait=5
MinJobAge=300
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
StateSaveLocation=$STATE/ctld
SlurmdSpoolDir=$STATE/slurmd
SlurmctldPidFile=$RUN/slurmctld.pid
SlurmdPidFile=$RUN/slurmd.pid
SlurmctldLogFile=$LOGS/slurmctld.log
SlurmdLogFile=$LOGS/slurmd.log
$node State=UNKNOWN
PartitionName=cpu Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
  mv "$CONF.tmp" "$CONF"
}

start_munge() {
  if pid_alive "$MUNGE_RUN/munged.pid"; then return 0; fi
  mkdir -p "$MUNGE_RUN" /var/log/munge /var/lib/munge /etc/munge
  if [ ! -s "$MUNGE_KEY" ]; then
    mungekey --create --keyfile="$MUNGE_KEY" >/dev/null 2>&1 \
      || dd if=/dev/urandom of="$MUNGE_KEY" bs=1 count=1024 status=none
  fi
  chown munge:munge "$MUNGE_RUN" /var/log/munge /var/lib/munge /etc/munge "$MUNGE_KEY"
  chmod 0700 /etc/munge /var/log/munge
  chmod 0755 "$MUNGE_RUN"
  chmod 0400 "$MUNGE_KEY"
  runuser -u munge -- munged >/dev/null 2>&1 || die "munged failed to start: $(last_line "$MUNGE_LOG")"
}

start_daemon() {  # name
  local name=$1 pidf="$RUN/$1.pid"
  if pid_alive "$pidf"; then return 0; fi
  "$name" >/dev/null 2>&1 || die "$name failed to start: $(last_line "$LOGS/$name.log")"
}

node_state() { sinfo -h -N -n "$(node_name)" -o %T 2>/dev/null | head -n 1; }

up() {
  need_root up
  local t0=$SECONDS  # the time to an idle node includes any install
  install_packages
  if pid_alive "$RUN/slurmctld.pid" && pid_alive "$RUN/slurmd.pid" && [ "$(node_state)" = idle ]; then
    say "already up: node $(node_name) idle, partition cpu"
    return 0
  fi
  mkdir -p "$STATE/ctld" "$STATE/slurmd" "$LOGS" "$RUN"
  write_conf
  start_munge
  start_daemon slurmctld
  start_daemon slurmd
  local state=""
  while [ $((SECONDS - t0)) -lt "$WAIT_S" ]; do
    state=$(node_state)
    case "$state" in
      idle|mixed|allocated) say "up in $((SECONDS - t0)) s: node $(node_name) $state, partition cpu ($CONF)"; return 0 ;;
    esac
    for d in slurmctld slurmd; do
      pid_alive "$RUN/$d.pid" || die "$d exited: $(last_line "$LOGS/$d.log")"
    done
    sleep 0.5
  done
  die "node $(node_name) not idle after $WAIT_S s (state '${state:-unknown}'): $(last_line "$LOGS/slurmctld.log")"
}

stop_pidfile() {  # pidfile name
  local pidf=$1 name=$2 pid
  [ -s "$pidf" ] || return 0
  pid=$(cat "$pidf")
  if kill -0 "$pid" 2>/dev/null; then
    kill -TERM "$pid" 2>/dev/null || true
    for _ in $(seq 1 40); do kill -0 "$pid" 2>/dev/null || break; sleep 0.25; done
    if kill -0 "$pid" 2>/dev/null; then kill -KILL "$pid" 2>/dev/null || true; fi
  fi
  rm -f "$pidf"
  say "stopped $name"
}

down() {
  need_root down
  # slurmd first (it would re-register), then the controller, then munge
  stop_pidfile "$RUN/slurmd.pid" slurmd
  stop_pidfile "$RUN/slurmctld.pid" slurmctld
  stop_pidfile "$MUNGE_RUN/munged.pid" munged
  local left="" n
  for n in slurmctld slurmd slurmstepd munged; do
    left+=$(pgrep -x "$n" | sed "s/^/$n:/" | tr '\n' ' ' || true)
  done
  [ -z "$left" ] || die "daemons still running after down: $left"
  say "down: no slurmctld, slurmd, slurmstepd or munged left"
}

status() {
  local rc=0
  for d in munged slurmctld slurmd; do
    local pidf="$RUN/$d.pid"; [ "$d" = munged ] && pidf="$MUNGE_RUN/munged.pid"
    if pid_alive "$pidf"; then say "$d running (pid $(cat "$pidf"))"; else say "$d not running"; rc=1; fi
  done
  if [ $rc -eq 0 ]; then say "node $(node_name): $(node_state)"; fi
  return $rc
}

case "${1:-}" in
  up) up ;;
  down) down ;;
  status) status ;;
  *) echo "usage: $0 up|down|status" >&2; exit 2 ;;
esac
