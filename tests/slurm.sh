#!/usr/bin/env bash
# A real single-node SLURM cluster (Debian's slurm-wlm 22.05 and munge): the script starts munged,
# slurmctld and slurmd itself, all in a private temporary folder on ports of its own, then
# - runs pipelines/slurm/volmesh-array.sbatch as the README says: an array of 4 cases, one of them a
#   truncated image, and the summary job after it (afterany); checks the meshes, the failed case (no
#   mesh left), the summary and every job's state and exit code;
# - cancels a running task, resubmits the array and checks that only that case is redone;
# - runs the Snakemake workflow through its SLURM profile (a failing case, then the summary);
# - cancels every job, stops the daemons and checks that no process it started is left.
# Skipped (exit 77, saying why) only where SLURM is not installed or its daemons stop as they start; CI
# has the packages (docker/install-deps.sh), so there it runs.
set -u
volmesh=$(realpath "$1")
source_dir=$(realpath "$2")
work=$(mktemp -d)
chmod 0700 "$work"  # not world-writable: the munge key, the spool and the state are root's alone
source "$(dirname "$0")/cli_lib.sh"
export PATH=$PATH:/usr/sbin:/sbin  # the daemons, for a caller whose PATH lacks them
# A test started inside a SLURM job (or with sbatch defaults set) must not hand them to this cluster.
for v in $(compgen -e | grep -E '^(SLURM|SBATCH|SALLOC|SRUN|SQUEUE|SINFO|SCONTROL|SCANCEL)_'); do unset "$v"; done
unset VOLMESH  # the array script and the summary job run the volmesh on the PATH, as the README has it
export SLURM_CONF=$work/slurm.conf

t_start=$(date +%s.%N)
t_phase=$t_start
# phase NAME DETAIL: one line of the phase log, with the seconds since the previous one.
phase() {
  local t
  t=$(date +%s.%N)
  echo "slurm: $1 ($(awk -v a="$t_phase" -v b="$t" 'BEGIN { printf "%.1f", b - a }') s)${2:+: $2}"
  t_phase=$t
}

# gone PID: the process has ended (a zombie not yet waited for counts as ended).
gone() { [ -z "$1" ] || ! kill -0 "$1" 2>/dev/null || [ "$(ps -o stat= -p "$1" 2>/dev/null | cut -c1)" = Z ]; }
# wait_until SECONDS COMMAND...: polls COMMAND every 0.2 s; false if it never succeeded in time.
wait_until() {
  local deadline=$(($(date +%s) + $1))
  shift
  until "$@"; do
    [ "$(date +%s)" -lt "$deadline" ] || return 1
    sleep 0.2
  done
}
# ours: every process other than this script that has the temporary folder in its command line, its
# working directory or an open file: the daemons, slurmstepd (which writes the slurmd log; it outlives
# slurmd), the jobs' shells and volmesh. One line each: pid, parent pid, command line.
ours() {
  python3 - "$work" $$ <<'PY'
import os, sys
work, script = sys.argv[1], int(sys.argv[2])
for pid in sorted(int(p) for p in os.listdir("/proc") if p.isdigit()):
    if pid in (script, os.getpid(), os.getppid()):
        continue
    try:
        cmd = open(f"/proc/{pid}/cmdline", "rb").read().replace(b"\0", b" ").decode(errors="replace").strip()
        ppid = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()[1]
        paths = [os.readlink(f"/proc/{pid}/cwd")]
        paths += [os.readlink(f"/proc/{pid}/fd/{fd}") for fd in os.listdir(f"/proc/{pid}/fd")]
    except OSError:  # ended meanwhile, or a kernel thread
        continue
    if work in cmd or any(p == work or p.startswith(work + "/") for p in paths):
        print(pid, ppid, cmd)
PY
}
no_process_ours() { [ -z "$(ours)" ]; }
queue_empty() { local q; q=$(squeue -h -o %i 2>&1) && [ -z "$q" ]; }
show_logs() {
  local f
  for f in munged.out slurmctld.log slurmd.log; do
    [ -s "$work/$f" ] && echo "--- $f (last 40 lines)" && tail -n 40 "$work/$f"
  done
}

munged_pid='' ctld_pid='' slurmd_pid='' stopped=''
# stop_pid NAME PID: SIGTERM, then SIGKILL (a failure) if it has not ended within 15 s; reaped.
stop_pid() {
  gone "$2" && { wait "$2" 2>/dev/null; return 0; }
  kill -TERM "$2" 2>/dev/null
  if ! wait_until 15 gone "$2"; then
    fail "$1 (pid $2) did not stop on SIGTERM"
    kill -KILL "$2" 2>/dev/null
  fi
  wait "$2" 2>/dev/null
}
# stop_cluster: every job cancelled (and its slurmstepd ended), then slurmd, slurmctld, munged; asserts
# that no process of the test is left and kills any that is.
stop_cluster() {
  [ -n "$stopped" ] && return 0
  stopped=1
  cd / || true
  if [ -n "${snk_pid:-}" ] && ! gone "$snk_pid"; then  # interrupted: snakemake cancels its jobs on SIGINT
    kill -INT "$snk_pid"
    wait_until 40 gone "$snk_pid" || kill -KILL "$snk_pid"
    wait "$snk_pid" 2>/dev/null
  fi
  if [ -n "$ctld_pid" ] && ! gone "$ctld_pid"; then
    local jobs
    jobs=$(squeue -h -o %i 2>/dev/null)
    [ -n "$jobs" ] && scancel $jobs
    wait_until 60 queue_empty || fail "jobs still queued after scancel: $(squeue 2>&1)"
  fi
  [ -n "$slurmd_pid" ] && { wait_until 30 no_process_ours_but_daemons || fail "job steps still running: $(ours)"; }
  stop_pid slurmd "$slurmd_pid"
  stop_pid slurmctld "$ctld_pid"
  stop_pid munged "$munged_pid"
  local left
  wait_until 10 no_process_ours
  left=$(ours)
  if [ -n "$left" ]; then
    fail "processes left: $left"
    kill -KILL $(cut -d' ' -f1 <<<"$left") 2>/dev/null
  fi
}
# The job steps have ended: nothing of ours runs but the three daemons and their children (slurmctld's
# slurmscriptd); slurmstepd is not one, it is reparented to init.
no_process_ours_but_daemons() {
  [ -z "$(ours | grep -vE "^[0-9]+ +($munged_pid|$ctld_pid|$slurmd_pid) |^($munged_pid|$ctld_pid|$slurmd_pid) ")" ]
}
cleanup() {
  local rc=$?
  trap - EXIT
  stop_cluster
  [ "$failures" -gt 0 ] && [ "$rc" -eq 0 ] && rc=1
  [ "$rc" -ne 0 ] && [ "$rc" -ne 77 ] && show_logs
  rm -rf "$work"
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 143' TERM INT HUP
skip() {
  echo "SKIP: $*"
  exit 77
}

# --- the cluster -------------------------------------------------------------------------------
for c in munged munge unmunge slurmctld slurmd sbatch squeue scontrol scancel sinfo; do
  command -v $c >/dev/null || skip "$c missing: SLURM needs the Debian packages slurm-wlm and munge"
done
[ "$(id -u)" -eq 0 ] || skip "not root: slurmd runs jobs as their user and this cluster's SlurmUser is root"
command -v snakemake >/dev/null || fail "snakemake missing (Debian package snakemake)"

dd if=/dev/urandom of="$work/munge.key" bs=1024 count=1 status=none && chmod 0400 "$work/munge.key"
# --force: munged wants its socket's folder searchable by all; this one is 0700, for root alone.
munged --foreground --force --socket="$work/munge.socket" --key-file="$work/munge.key" \
  --pid-file="$work/munged.pid" --log-file="$work/munged.log" --seed-file="$work/munged.seed" \
  >"$work/munged.out" 2>&1 &
munged_pid=$!
munge_works() { munge -n -S "$work/munge.socket" 2>/dev/null | unmunge -S "$work/munge.socket" >/dev/null 2>&1; }
if ! wait_until 10 munge_works; then
  cat "$work/munged.out"
  skip "munged did not start (log above)"
fi

# Two free ports next to each other, for slurmctld and slurmd (not SLURM's 6817/6818: a real cluster's).
read -r ctld_port slurmd_port < <(python3 - <<'PY'
import random, socket
def free(port):
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        s.bind(("0.0.0.0", port))
        return True
    except OSError:
        return False
    finally:
        s.close()
for _ in range(500):
    p = random.randrange(20000, 29999)
    if free(p) and free(p + 1):
        print(p, p + 1)
        break
PY
)
[ -n "${slurmd_port:-}" ] || skip "no two free ports between 20000 and 30000"
# The node as slurmd sees this machine; its memory a little below (more than the hardware drains it).
hw=$(slurmd -C 2>/dev/null | head -1)
hw_field() { tr ' ' '\n' <<<"$hw" | sed -n "s/^$1=//p"; }
cpus=$(hw_field CPUs) mem=$(hw_field RealMemory)
[ -n "$cpus" ] && [ -n "$mem" ] || skip "slurmd -C does not describe this machine: $hw"
node=volmesh1
mkdir "$work/state" "$work/spool"
cat >"$work/slurm.conf" <<CONF
ClusterName=volmeshtest
SlurmctldHost=localhost
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$work/munge.socket
# No cgroups here: processes tracked by their parent pids, no task binding, no accounting.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
# Cores are the consumable: two 1-CPU array tasks run at once.
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/builtin
# Schedule at once when a job is submitted or ends (the default waits up to 3 s).
SchedulerParameters=batch_sched_delay=0
ReturnToService=2
# Finished jobs stay known to scontrol for 5 minutes (there is no slurmdbd, so no sacct): every check
# happens well within that.
MinJobAge=300
# scancel: SIGTERM, then SIGKILL after 10 s (volmesh stops within a step and exits 130).
KillWait=10
InactiveLimit=0
MailProg=/bin/true
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
NodeName=$node NodeAddr=127.0.0.1 $(tr ' ' '\n' <<<"$hw" | grep -E '^(CPUs|Boards|SocketsPerBoard|CoresPerSocket|ThreadsPerCore)=' | tr '\n' ' ')RealMemory=$((mem * 9 / 10))
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
slurmctld -D -f "$work/slurm.conf" >"$work/slurmctld.out" 2>&1 &
ctld_pid=$!
slurmd -D -N $node -f "$work/slurm.conf" >"$work/slurmd.out" 2>&1 &
slurmd_pid=$!
node_idle() {
  gone "$ctld_pid" && return 0
  gone "$slurmd_pid" && return 0
  scontrol show node -o $node 2>/dev/null | grep -q "State=IDLE "
}
wait_until 30 node_idle
for d in slurmctld:$ctld_pid slurmd:$slurmd_pid; do
  if gone "${d#*:}"; then
    cat "$work/${d%:*}.out"
    skip "${d%:*} cannot run on this machine: it stopped at start (log above)"
  fi
done
if ! scontrol show node -o $node 2>/dev/null | grep -q "State=IDLE "; then
  fail "node $node not idle after 30 s: $(sinfo 2>&1; scontrol show node -o $node 2>&1)"
  finish
fi
phase "cluster up" "node $node idle, $cpus CPUs, ports $ctld_port/$slurmd_port"

# --- the cases -------------------------------------------------------------------------------------
# The liver (the slow case: 4 s, long enough to be cancelled while it runs; first, so that it runs beside
# the others), 2 small label maps (a second each) and a truncated image. Jobs ask for 500 MB instead of
# the script's and the profile's 8 GB (the machine may have less; this node's memory is not enforced).
cd "$work" || exit 1
mkdir in bin
ln -s "$volmesh" bin/volmesh
export PATH=$work/bin:$PATH
make_labels in/a.nrrd 8
make_labels in/b.nrrd 9
head -c 300 in/a.nrrd >in/broken.nrrd
cp "$source_dir/testdata/liver.inr.gz" in/liver.inr.gz
cat >cases.csv <<'CSV'
case_id,input,labels
# a comment line, which neither the case count nor the case numbers include
liver,in/liver.inr.gz,
alpha,in/a.nrrd,
beta,in/b.nrrd,"1,2"
broken,in/broken.nrrd,
CSV
array_script=$source_dir/pipelines/slurm/volmesh-array.sbatch
# submit VAR WHAT SBATCH_ARGS...: sbatch --parsable, the job id into VAR; a refused submission ends the
# test (nothing after it could pass).
submit() {
  local id
  id=$(sbatch --parsable --mem=500M "${@:3}" 2>"$work/sbatch.err")
  if ! [[ $id =~ ^[0-9]+$ ]]; then
    fail "sbatch of $2: '$id' $(cat "$work/sbatch.err")"
    finish
  fi
  printf -v "$1" %s "$id"
}

# job_field JOB FIELD: the field of `scontrol show job` (one job or array task).
job_field() { scontrol show job -o "$1" 2>/dev/null | head -1 | tr ' ' '\n' | sed -n "s/^$2=//p" | head -1; }
# expect_job JOB STATE EXITCODE WHAT
expect_job() {
  local state code
  state=$(job_field "$1" JobState) code=$(job_field "$1" ExitCode)
  [ "$state" = "$2" ] && [ "$code" = "$3" ] || fail "$4 (job $1): JobState=$state ExitCode=$code, expected $2 $3"
}
# wait_for WHAT SECONDS COMMAND...: polls COMMAND; the test ends (failed) if it has not succeeded in time
# or if the node stops taking jobs (drained after a launch failure, down), since nothing after could pass.
wait_for() {
  local what=$1 deadline=$(($(date +%s) + $2)) state
  shift 2
  until "$@"; do
    state=$(scontrol show node -o $node 2>&1 | grep -o 'State=[^ ]*')
    case $state in
      '' | *DRAIN* | *DOWN* | *FAIL* | *NOT_RESPONDING* | *UNKNOWN*)
        fail "$what: node $node ${state:-unknown to slurmctld}: $(scontrol show node $node 2>&1 | grep -i reason)"
        finish
        ;;
    esac
    if [ "$(date +%s)" -ge "$deadline" ]; then
      fail "$what: not done after $2 s: $(squeue 2>&1)"
      finish
    fi
    sleep 0.2
  done
}
# wait_jobs WHAT: every job of the cluster ended (2 minutes at most).
wait_jobs() { wait_for "$1" 120 queue_empty; }
# check_case DIR CASE: a finished case: mesh, report (valid, the options given), completion record.
check_case() {
  for f in mesh.vtu mesh.faces.vtu report.json log.txt done.json; do [ -s "$1/$2/$f" ] || fail "$1/$2: $f missing"; done
  python3 - "$1/$2/report.json" "$2" <<'PY' || fail "$1/$2: report"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["check"]["ok"] and r["tets"] > 100 and r["parameters"]["preset"] == "coarse", (r["check"], r["tets"], r["parameters"])
assert sys.argv[2] != "beta" or r["parameters"]["labels"] == [1, 2], r["parameters"]
PY
  "$volmesh" stats "$1/$2/mesh.vtu" --strict >/dev/null 2>&1 || fail "$1/$2/mesh.vtu: volmesh stats --strict: exit $?"
}
# check_broken DIR: the truncated case failed and left no mesh, report, record or temporary.
check_broken() {
  for f in mesh.vtu mesh.faces.vtu report.json done.json; do [ ! -e "$1/broken/$f" ] || fail "$1/broken: $f left"; done
  [ -z "$(find "$1" -name '.tmp-*')" ] || fail "$1: temporaries left: $(find "$1" -name '.tmp-*')"
}
# check_summary DIR OK SKIPPED FAILED STATUSES: summary.json's counts, summary.csv's status per case.
check_summary() {
  python3 - "$@" <<'PY' || fail "$1/summary: $(cat "$1/summary.csv" 2>&1)"
import csv, json, sys
out, counts, statuses = sys.argv[1], tuple(map(int, sys.argv[2:5])), sys.argv[5].split(",")
rows = list(csv.DictReader(open(f"{out}/summary.csv")))
assert [r["case_id"] for r in rows] == ["liver", "alpha", "beta", "broken"], rows
assert [r["status"] for r in rows] == statuses, [r["status"] for r in rows]
broken = rows[3]
assert broken["exit_code"] == "65" and "broken.nrrd: truncated file" in broken["error"], broken
assert all(r["valid"] == "yes" and int(r["tets"]) > 100 for r in rows if r["case_id"] != "broken"), rows
s = json.load(open(f"{out}/summary.json"))
assert (s["ok"], s["skipped"], s["failed"]) == counts, s
PY
}

# --- the array and its summary job, as the README has them ---------------------------------------
n=$(($(grep -cv '^\s*\(#\|$\)' cases.csv) - 1))
[ "$n" -eq 4 ] || fail "the README's case count gives $n, not 4"
submit job "the array" --array=1-$n "$array_script" cases.csv runs --preset coarse
submit sum "the summary job" --dependency=afterany:$job --wrap "volmesh batch cases.csv --out runs -- --preset coarse"
[ "$(job_field "$sum" JobState)" = PENDING ] || fail "summary job $sum did not wait for the array: $(job_field "$sum" JobState)"
wait_jobs "array"
for t in 1 2 3; do expect_job "${job}_$t" COMPLETED 0:0 "array task $t"; done
expect_job "${job}_4" FAILED 1:0 "array task 4 (broken: batch exits 1 when its case failed)"
expect_job "$sum" FAILED 1:0 "summary job (exit 1: the broken case failed again)"
for t in 1 2 3 4; do
  [ "$(job_field "${job}_$t" JobName)" = volmesh ] || fail "task $t: job name $(job_field "${job}_$t" JobName), not the script's"
  [ -s "volmesh-${job}_$t.out" ] || fail "task $t: its output volmesh-${job}_$t.out (the script's --output) missing"
  # afterany: the summary job started once every task had ended.
  [[ ! "$(job_field "$sum" StartTime)" < "$(job_field "${job}_$t" EndTime)" ]] ||
    fail "summary job started $(job_field "$sum" StartTime), before task $t ended $(job_field "${job}_$t" EndTime)"
done
grep -q "batch: 1 done, 0 skipped (done before), 0 failed" "volmesh-${job}_1.out" || fail "task 1: $(cat "volmesh-${job}_1.out")"
for f in "volmesh-${job}_4.out" runs/broken/log.txt; do grep -q "broken.nrrd: truncated file" "$f" || fail "task 4: the error is not in $f"; done
for c in alpha beta liver; do check_case runs $c; done
check_broken runs
# The summary job did none of the tasks' work again (same options: the cases were skipped).
check_summary runs 0 3 1 skipped,skipped,skipped,failed
grep -q "summary in runs/summary.csv" "slurm-$sum.out" || fail "summary job: $(cat "slurm-$sum.out")"
phase "array done" "tasks COMPLETED x3, FAILED (exit 1) for the broken case, summary job after them"

# --- resume: a task cancelled while it meshes, the array submitted again ---------------------------
submit job "the array (resume)" --array=1-$n "$array_script" cases.csv runs2 --preset coarse
# Task 1, the liver, meshes for 4 s: cancelled as soon as its case has started.
wait_for "resume: task 1 starting" 60 test -e runs2/liver/log.txt
scancel "${job}_1"
wait_jobs "resume, first run"
expect_job "${job}_1" CANCELLED 130:0 "resume: the cancelled task (volmesh exits 130 on SIGTERM)"
grep -q "interrupted" "volmesh-${job}_1.out" || fail "resume: the cancelled task did not stop mid-case: $(cat "volmesh-${job}_1.out")"
for f in mesh.vtu mesh.faces.vtu report.json done.json; do [ ! -e "runs2/liver/$f" ] || fail "resume: cancelled case left $f"; done
[ -z "$(find runs2 -name '.tmp-*')" ] || fail "resume: temporaries left: $(find runs2 -name '.tmp-*')"
for t in 2 3; do expect_job "${job}_$t" COMPLETED 0:0 "resume: task $t"; done
before=$(stat -c %y runs2/alpha/mesh.vtu runs2/alpha/done.json runs2/beta/report.json)
submit job2 "the array again" --array=1-$n "$array_script" cases.csv runs2 --preset coarse
submit sum "the summary job again" --dependency=afterany:$job2 --wrap "volmesh batch cases.csv --out runs2 -- --preset coarse"
wait_jobs "resume, second run"
for t in 1 2 3; do expect_job "${job2}_$t" COMPLETED 0:0 "resubmitted task $t"; done
expect_job "${job2}_4" FAILED 1:0 "resubmitted task 4 (broken)"
for t in 2 3; do
  grep -q "batch: 0 done, 1 skipped (done before), 0 failed" "volmesh-${job2}_$t.out" ||
    fail "resubmitted task $t was not skipped: $(cat "volmesh-${job2}_$t.out")"
done
[ "$(stat -c %y runs2/alpha/mesh.vtu runs2/alpha/done.json runs2/beta/report.json)" = "$before" ] ||
  fail "resubmission rewrote finished cases"
grep -q "batch: 1 done, 0 skipped (done before), 0 failed" "volmesh-${job2}_1.out" ||
  fail "resubmitted task 1 did not mesh the cancelled case: $(cat "volmesh-${job2}_1.out")"
for c in alpha beta liver; do check_case runs2 $c; done
check_broken runs2
check_summary runs2 0 3 1 skipped,skipped,skipped,failed
expect_job "$sum" FAILED 1:0 "resubmitted summary job"
phase "resume" "task 1 CANCELLED (exit 130) mid-case, left no output; resubmitted: 2 skipped, it meshed"

# --- the Snakemake workflow through its SLURM profile ----------------------------------------------
# snk MANIFEST LOG: the workflow on the cluster. CI=true: Snakemake 7 checks its cluster jobs every second
# instead of every 10 s (its own switch for CI). Snakemake waits for its jobs forever and finishes them on
# SIGTERM: SIGINT after 2 minutes (it then cancels them); in the background, so that a signal to this
# script is handled at once (cleanup interrupts it).
snk_pid=
snk() {
  CI=true timeout -s INT -k 30 120 snakemake -s "$source_dir/pipelines/workflow/Snakefile" -d "$work/snk" \
    --profile "$source_dir/pipelines/workflow/profiles/slurm" --set-resources mesh:mem_mb=500 \
    --config manifest="$work/$1" out="$work/snk/runs" volmesh="$volmesh" args="--preset coarse" >"$2" 2>&1 &
  snk_pid=$!
  wait $snk_pid
  local rc=$?
  snk_pid=
  return $rc
}
grep -v liver cases.csv >snk_cases.csv
grep -v -e liver -e broken cases.csv >snk_good.csv
mkdir snk
snk snk_cases.csv snk1.log; rc=$?
[ $rc -eq 1 ] || fail "snakemake with a broken case: exit $rc, expected 1: $(tail -5 snk1.log)"
ids=$(sed -n "s/^Submitted job .* with external jobid '\([0-9]*\)'.*/\1/p" snk1.log)
# 2 cases, the broken one twice (restart-times: 1 in the profile).
[ "$(wc -w <<<"$ids")" -eq 4 ] || fail "snakemake: $(wc -w <<<"$ids") jobs submitted, expected 4: $ids"
states=
for id in $ids; do
  [ "$(job_field "$id" JobName)" = volmesh-mesh ] || fail "snakemake job $id: name $(job_field "$id" JobName)"
  [ "$(job_field "$id" TimeLimit)" = 02:00:00 ] || fail "snakemake job $id: time limit $(job_field "$id" TimeLimit), not the rule's 120 min"
  [ -s "snk/slurm-logs/$id.out" ] || fail "snakemake job $id: snk/slurm-logs/$id.out missing"
  states="$states $(job_field "$id" JobState)"
done
[ "$(tr ' ' '\n' <<<"$states" | sort | tr '\n' ' ')" = " COMPLETED COMPLETED FAILED FAILED " ] ||
  fail "snakemake job states:$states"
for c in alpha beta; do
  [ -s snk/runs/$c/mesh.vtu ] && [ -s snk/runs/$c/report.json ] || fail "snakemake: $c outputs missing"
done
[ ! -e snk/runs/broken/mesh.vtu ] && [ ! -e snk/runs/broken/report.json ] || fail "snakemake: the failed job's outputs were left"
[ ! -e snk/runs/summary.csv ] || fail "snakemake: a summary although a case failed"
before=$(stat -c %y snk/runs/alpha/mesh.vtu snk/runs/beta/report.json)
snk snk_good.csv snk2.log || fail "snakemake without the broken case: exit $?: $(tail -5 snk2.log)"
! grep -q "^Submitted job" snk2.log || fail "snakemake redid finished cases: $(grep "^Submitted job" snk2.log)"
[ "$(stat -c %y snk/runs/alpha/mesh.vtu snk/runs/beta/report.json)" = "$before" ] || fail "snakemake rewrote finished cases"
python3 - snk/runs <<'PY' || fail "snakemake summary: $(cat snk/runs/summary.csv 2>&1)"
import csv, json, sys
rows = list(csv.DictReader(open(f"{sys.argv[1]}/summary.csv")))
assert [r["case_id"] for r in rows] == ["alpha", "beta"] and all(r["valid"] == "yes" and int(r["tets"]) > 100 for r in rows), rows
r = json.load(open(f"{sys.argv[1]}/beta/report.json"))
assert r["parameters"]["labels"] == [1, 2] and r["parameters"]["preset"] == "coarse", r["parameters"]
PY
phase "snakemake" "4 jobs through sbatch (the broken case failed twice), then the summary"

# --- down -----------------------------------------------------------------------------------------
stop_cluster
phase "cluster down"
left=$(ours)
for p in $munged_pid $ctld_pid $slurmd_pid; do gone $p || left="$left $p"; done
[ -z "$left" ] && echo "slurm: no process left" || fail "processes left: $left"
echo "slurm: $(awk -v a="$t_start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.0f", b - a }') s in all"
finish
