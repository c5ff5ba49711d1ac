#!/usr/bin/env bash
# seac reproduce --backend slurm against a real single-node Slurm (Debian
# slurm-wlm 22.05 + munge), started here on localhost and stopped on exit:
# a two-run sweep with a tiny budget is submitted as a job array, waited for,
# and read back with --status and --report. Also: an unreachable Slurm gives
# one line and a non-zero exit.
# Usage: slurm_test.sh SEAC_BINARY       (as root; ctest runs it as train_slurm)
set -euo pipefail
seac=$1
if [[ $(id -u) -ne 0 ]]; then echo "slurm_test: needs root (munged, slurmd)"; exit 77; fi
for t in munged slurmctld slurmd sbatch squeue sinfo; do
  command -v "$t" >/dev/null || { echo "slurm_test: $t missing (apt-get install slurm-wlm munge)"; exit 1; }
done

T=$(mktemp -d /tmp/seac-slurm-test.XXXXXX)
started_munge=0
cleanup() {
  for p in "$T/slurmd.pid" "$T/slurmctld.pid"; do
    [[ -f $p ]] && kill "$(cat "$p")" 2>/dev/null || true
  done
  if [[ $started_munge -eq 1 && -f /run/munge/munged.pid ]]; then kill "$(cat /run/munge/munged.pid)" 2>/dev/null || true; fi
  sleep 1
  rm -rf "$T"
}
trap cleanup EXIT
fail() { echo "slurm_test: FAILED: $*"; for f in "$T"/*.log; do echo "== $f"; tail -20 "$f"; done; exit 1; }

cat > "$T/tiny.toml" <<'EOF'
seeds = [1, 2]
eval_episodes = 2
[[task]]
name = "tiny"
preset = "lbf-10x10-3p-3f"
steps = 200
algos = ["iac"]
set = ["log_interval=100", "eval_interval=0", "save_interval=100"]
EOF

host=$(hostname -s)
port=$((20000 + RANDOM % 20000))
write_conf() {  # $1: file, $2: controller port
  cat > "$1" <<EOF
ClusterName=seactest
SlurmctldHost=$host
SlurmUser=root
SlurmctldPort=$2
SlurmdPort=$(($2 + 1))
AuthType=auth/munge
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MpiDefault=none
MessageTimeout=5
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
}
mkdir -p "$T/state" "$T/spool"
write_conf "$T/slurm.conf" "$port"

# 1. No controller is running: one line, non-zero exit, nothing submitted.
export SLURM_CONF=$T/slurm.conf
if "$seac" reproduce --backend slurm --file "$T/tiny.toml" --out "$T/nowhere" > "$T/out1" 2> "$T/err1"; then
  fail "submitting without a controller succeeded"
fi
[[ $(wc -l < "$T/err1") -eq 1 ]] || fail "unreachable Slurm: expected one error line, got: $(cat "$T/err1")"
grep -q "seac: error: reproduce: sbatch refused the job" "$T/err1" || fail "unexpected message: $(cat "$T/err1")"

# 2. munge, then the controller and the node daemon.
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  mkdir -p /run/munge /var/log/munge /var/lib/munge
  chown munge:munge /run/munge /var/log/munge /var/lib/munge
  [[ -f /etc/munge/munge.key ]] || { dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null;
                                     chown munge:munge /etc/munge/munge.key; chmod 400 /etc/munge/munge.key; }
  su -s /bin/sh munge -c munged
  started_munge=1
  munge -n | unmunge >/dev/null || fail "munge does not work"
fi
slurmctld -f "$T/slurm.conf"
slurmd -f "$T/slurm.conf"
for _ in $(seq 60); do
  sinfo -h -o %t 2>/dev/null | grep -qE "idle|mix" && break
  sleep 0.5
done
sinfo -h -o %t | grep -qE "idle|mix" || fail "the node did not come up: $(sinfo 2>&1)"

# 3. Submit the sweep, wait for the array, read it back.
"$seac" reproduce --backend slurm --file "$T/tiny.toml" --out "$T/sweep" --slurm-cpus 1 > "$T/out2" \
  || fail "submit: $(cat "$T/out2")"
grep -q "submitted Slurm job" "$T/out2" || fail "no job id: $(cat "$T/out2")"
job=$(sed -n 's/.*"job_id": "\([0-9]*\)".*/\1/p' "$T/sweep/slurm/job.json")
[[ -n $job ]] || fail "no job id in job.json"
for _ in $(seq 240); do
  [[ -z $(squeue -h -j "$job" 2>/dev/null) ]] && break
  sleep 0.5
done
[[ -z $(squeue -h -j "$job" 2>/dev/null) ]] || fail "job $job still queued after 120 s: $(squeue)"
"$seac" reproduce --status "$T/sweep" > "$T/status"
grep -q "2 runs: 2 done" "$T/status" || { cat "$T/sweep/slurm/"task-*.out; fail "status: $(cat "$T/status")"; }
# The array tasks wrote each run's curve.csv, what git keeps for the report.
for d in "$T"/sweep/tiny/iac/seed*/; do
  head -1 "$d/curve.csv" 2>/dev/null | grep -q "^timesteps,return_mean,agent0/return,.*wall_seconds$" \
    || fail "no curve.csv in $d"
done
"$seac" reproduce --report "$T/sweep" > /dev/null
grep -q "| tiny | iac | 2/2 |" "$T/sweep/report/REPORT.md" || fail "report: $(cat "$T/sweep/report/REPORT.md")"
# Submitting again: nothing is left to run.
"$seac" reproduce --backend slurm --file "$T/tiny.toml" --out "$T/sweep" | grep -q "nothing to submit" \
  || fail "resubmitting a finished sweep"
echo "slurm_test: 1 passed, 0 failed"
