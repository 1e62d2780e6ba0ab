#!/usr/bin/env bash
# volmesh batch: a manifest of 4 cases with one corrupt gives 3 meshes and one failure in the summary; a
# rerun does no work; each input is read for its digest once (by the case's process on a first run, by
# the batch when it checks a finished case); the progress line on a terminal; a case killed with kill -9
# half-way leaves nothing that looks finished, the summary written so far says it was running, and the
# rerun completes it; a folder of images is a manifest too; a SLURM-style single case writes no summary; FIFOs,
# byte order marks, case ids and options that would break the run's folder.
set -u
volmesh=$1
data=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
source "$(dirname "$0")/cli_lib.sh"
mkdir "$work/in"
make_labels "$work/in/a.nrrd" 8
make_labels "$work/in/b.nrrd" 9
make_labels "$work/in/c.nrrd" 10
head -c 300 "$work/in/a.nrrd" >"$work/in/broken.nrrd"
cat >"$work/cases.csv" <<'CSV'
case_id,input,labels,options
alpha,in/a.nrrd,,--preset coarse
beta,in/b.nrrd,"1,2",
broken,in/broken.nrrd,,
gamma,in/c.nrrd,1,--no-pump
CSV

strace -qq -e trace=openat -o "$work/run1.strace" "$volmesh" batch "$work/cases.csv" --out "$work/run" --jobs 2 -- --facet-angle 25 >"$work/run1.out" 2>&1; rc=$?
[ $rc -eq 1 ] || fail "first run: exit $rc, expected 1 (one case failed): $(cat "$work/run1.out")"
read_inputs=$(grep -E 'in/[abc][.]nrrd.,' "$work/run1.strace")
[ -z "$read_inputs" ] || fail "first run: the batch read inputs itself: $read_inputs"
for c in alpha beta gamma; do
  for f in mesh.vtu mesh.faces.vtu report.json log.txt done.json; do [ -s "$work/run/$c/$f" ] || fail "$c: $f missing"; done
done
[ -e "$work/run/broken/mesh.vtu" ] || [ -e "$work/run/broken/done.json" ] && fail "broken: looks finished"
python3 - "$work/run" <<'PY' || fail "summary after the first run"
import csv, json, os, sys
rows = {r["case_id"]: r for r in csv.DictReader(open(f"{sys.argv[1]}/summary.csv"))}
assert [rows[c]["status"] for c in ("alpha", "beta", "broken", "gamma")] == ["ok", "ok", "failed", "ok"], rows
assert rows["broken"]["exit_code"] == "65" and "broken.nrrd" in rows["broken"]["error"], rows["broken"]
assert all(int(rows[c]["tets"]) > 100 and rows[c]["valid"] == "yes" for c in ("alpha", "beta", "gamma")), rows
s = json.load(open(f"{sys.argv[1]}/summary.json"))
assert (s["ok"], s["skipped"], s["failed"]) == (3, 0, 1), s
# Per-case and run-wide options reached the case: labels, preset, facet angle, pumping off.
rep = {c: json.load(open(f"{sys.argv[1]}/{c}/report.json")) for c in ("alpha", "beta", "gamma")}
assert rep["alpha"]["parameters"]["preset"] == "coarse" and rep["beta"]["parameters"]["labels"] == [1, 2], rep["beta"]["parameters"]
assert rep["gamma"]["parameters"]["labels"] == [1] and rep["gamma"]["parameters"]["pump"] is False, rep["gamma"]["parameters"]
assert all(r["criteria"]["facet_angle_deg"] == 25 for r in rep.values())
# Two jobs share the cores: each case got its share of threads (the options did not say).
share = max(1, len(os.sched_getaffinity(0)) // 2)
assert all(r["parameters"]["threads"] == share for r in rep.values()), [r["parameters"]["threads"] for r in rep.values()]
PY

# Rerun: nothing redone (the finished cases are skipped, their files untouched); the broken one fails again.
# The batch itself (strace without -f: not its cases) reads each finished case's input once, for its
# digest; on the first run it read none (the cases' own reports gave the digests).
before=$(stat -c %Y "$work/run/alpha/mesh.vtu" "$work/run/beta/report.json")
sleep 1
strace -qq -e trace=openat -o "$work/run2.strace" "$volmesh" batch "$work/cases.csv" --out "$work/run" --jobs 2 -- --facet-angle 25 >"$work/run2.out" 2>&1; rc=$?
for c in a b c; do
  n=$(grep -Ec "in/$c[.]nrrd.," "$work/run2.strace")
  [ "$n" -eq 1 ] || fail "rerun: the batch opened in/$c.nrrd $n times, expected 1 (its digest)"
done
[ $rc -eq 1 ] || fail "rerun: exit $rc"
[ "$(stat -c %Y "$work/run/alpha/mesh.vtu" "$work/run/beta/report.json")" = "$before" ] || fail "rerun rewrote finished cases"
python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); assert (s["ok"], s["skipped"], s["failed"]) == (0, 3, 1), s' "$work/run/summary.json" \
  || fail "rerun summary: $(cat "$work/run/summary.json" | head -5)"
# Changed parameters are a different case: redone.
"$volmesh" batch "$work/cases.csv" --out "$work/run" -- --facet-angle 28 >/dev/null 2>&1
python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); assert (s["ok"], s["skipped"]) == (3, 0), s' "$work/run/summary.json" \
  || fail "changed options did not redo the cases"

# kill -9 of the batch and its case half-way through: nothing that looks complete; the rerun finishes it.
cat >"$work/slow.csv" <<CSV
case_id,input,iso
skull,$data/skull_2.9.inr,2.9
CSV
# The skull at 2 mm: read and oracle in 0.02 s, refinement for 4 s or more on 2 cores.
slow=(--facet-size 2 --facet-distance 0.5 --cell-size 2 --radius-edge 2)
setsid "$volmesh" batch "$work/slow.csv" --out "$work/slow" -- "${slow[@]}" >/dev/null 2>&1 &
leader=$!
sleep 1.5  # mid-refinement
pgrep -P $leader >/dev/null || fail "kill test: the case was not running any more (too fast to test)"
grep -q "^skull,.*,running," "$work/slow/summary.csv" || fail "mid-run summary: $(cat "$work/slow/summary.csv" 2>&1)"
kill -9 -- -$leader
wait $leader 2>/dev/null
sleep 0.5
for f in mesh.vtu mesh.faces.vtu report.json done.json; do [ -e "$work/slow/skull/$f" ] && fail "after kill -9: $f exists"; done
"$volmesh" batch "$work/slow.csv" --out "$work/slow" -- --preset coarse >/dev/null 2>&1 || fail "rerun after kill -9: exit $?"
[ -s "$work/slow/skull/done.json" ] && [ -s "$work/slow/skull/mesh.vtu" ] || fail "rerun after kill -9 did not complete the case"
[ -z "$(find "$work/slow" -name '.tmp-*')" ] || fail "temporaries left: $(find "$work/slow" -name '.tmp-*')"

# --timeout: a case running too long is stopped cleanly (no output) and marked failed, the run goes on.
"$volmesh" batch "$work/slow.csv" --out "$work/timeout" --timeout 1 -- "${slow[@]}" >/dev/null 2>&1; rc=$?
[ $rc -eq 1 ] || fail "--timeout: exit $rc, expected 1"
grep -q "timed out after 1 s" "$work/timeout/summary.csv" || fail "--timeout: not in the summary: $(cat "$work/timeout/summary.csv")"
[ ! -e "$work/timeout/skull/mesh.vtu" ] && [ ! -e "$work/timeout/skull/done.json" ] || fail "--timeout: the stopped case left outputs"

# On a terminal, one line redrawn: done / failed / running, and the time left once a case is done
# (80 columns: the bar shortens so that the line fits.)
script -qec "stty cols 80; '$volmesh' batch '$work/cases.csv' --out '$work/tty' --jobs 2" /dev/null >"$work/tty.out" 2>&1
grep -q "0 done, 0 failed, 2 running" "$work/tty.out" || fail "progress line at the start: $(cat -v "$work/tty.out")"
grep -Eq "[0-9] done, [01] failed, [0-2] running, ETA [0-9]+ s" "$work/tty.out" || fail "progress line with ETA: $(cat -v "$work/tty.out")"
grep -q "3 done, 1 failed, 0 running" "$work/tty.out" || fail "progress line at the end: $(cat -v "$work/tty.out")"
awk -v RS='\r' '{ gsub(/\033\[K/, "") } /^batch  / && length($0) > 79 { bad = 1 } END { exit bad }' "$work/tty.out" || fail "progress line longer than the terminal: $(cat -v "$work/tty.out")"

# A folder is a manifest: one case per matching image, named after the file.
"$volmesh" batch "$work/in" --pattern 'a.nrrd' --pattern 'c.*' --out "$work/folder" -o mesh.msh >/dev/null 2>&1 || fail "folder: exit $?"
[ -s "$work/folder/a/mesh.msh" ] && [ -s "$work/folder/c/mesh.msh" ] && [ ! -e "$work/folder/b" ] || fail "folder cases: $(ls "$work/folder")"

# One case of a spread run (a SLURM array task): that case only, no summary; then the whole manifest
# once more writes the summary and skips it.
"$volmesh" batch "$work/cases.csv" --out "$work/array" --case-index 2 >/dev/null 2>&1 || fail "--case-index 2: exit $?"
[ -s "$work/array/beta/done.json" ] && [ ! -e "$work/array/alpha" ] && [ ! -e "$work/array/summary.csv" ] || fail "--case-index ran other cases or wrote a summary"
"$volmesh" batch "$work/cases.csv" --out "$work/array" --case-index 5 >/dev/null 2>&1; [ $? -eq 64 ] || fail "--case-index 5 of 4 not refused"
# Numbered from 1: 0 (a job array numbered from 0) ran every case in each task.
err=$("$volmesh" batch "$work/cases.csv" --out "$work/index0" --case-index 0 2>&1); rc=$?
[ $rc -eq 64 ] && grep -q -- "--case-index 0: cases are numbered 1 to 4" <<<"$err" || fail "--case-index 0: exit $rc: $err"
[ ! -e "$work/index0" ] || fail "--case-index 0 ran cases: $(ls "$work/index0")"

# A manifest saved by a spreadsheet as "CSV UTF-8" starts with a byte order mark: read as if it had none.
printf '\xef\xbb\xbfcase_id,input\nbom,in/a.nrrd\n' >"$work/bom.csv"
"$volmesh" batch "$work/bom.csv" --out "$work/bom" >/dev/null 2>&1 || fail "manifest with a byte order mark: exit $?"
[ -s "$work/bom/bom/done.json" ] || fail "manifest with a byte order mark: the case did not run"

# A FIFO for the manifest, or for a case's input, blocked the batch before any case started (hashing its
# inputs): the manifest is refused, the case fails alone and the others run.
mkfifo "$work/fifo.csv" "$work/in/fifo.nrrd"
err=$(timeout 20 "$volmesh" batch "$work/fifo.csv" --out "$work/fifo_manifest" 2>&1); rc=$?
[ $rc -eq 66 ] && grep -q "fifo.csv: is a named pipe" <<<"$err" || fail "FIFO manifest: exit $rc (124: it blocked): $err"
printf 'case_id,input\nfifo,in/fifo.nrrd\ngood,in/a.nrrd\n' >"$work/fifo_case.csv"
timeout 60 "$volmesh" batch "$work/fifo_case.csv" --out "$work/fifo_case" >/dev/null 2>&1; rc=$?
[ $rc -eq 1 ] || fail "FIFO case input: exit $rc, expected 1 (124: it blocked)"
python3 - "$work/fifo_case/summary.csv" <<'PY' || fail "FIFO case input: summary $(cat "$work/fifo_case/summary.csv")"
import csv, sys
rows = {r["case_id"]: r for r in csv.DictReader(open(sys.argv[1]))}
assert rows["fifo"]["status"] == "failed" and rows["fifo"]["exit_code"] == "66" and "fifo.nrrd: is a named pipe" in rows["fifo"]["error"], rows["fifo"]
assert rows["good"]["status"] == "ok", rows["good"]
PY

# Bad manifests: one line naming the file (and line), exit 65 / 66.
printf 'case_id,image\nx,a.nrrd\n' >"$work/nohdr.csv"
printf 'case_id,input\nx,a.nrrd\nx,b.nrrd\n' >"$work/dup.csv"
err=$("$volmesh" batch "$work/nohdr.csv" --out "$work/bad" 2>&1); rc=$?
[ $rc -eq 65 ] && grep -q "nohdr.csv:1" <<<"$err" || fail "no input column: exit $rc: $err"
err=$("$volmesh" batch "$work/dup.csv" --out "$work/bad" 2>&1); rc=$?
[ $rc -eq 65 ] && grep -q "dup.csv:3.*twice" <<<"$err" || fail "duplicate id: exit $rc: $err"
err=$("$volmesh" batch "$work/none.csv" --out "$work/bad" 2>&1); rc=$?
[ $rc -eq 66 ] || fail "missing manifest: exit $rc: $err"
# Case ids that cannot be a case's folder: the run's own summary files (a folder summary.csv made the
# summary unwritable after every case ran), hidden names, names two only by letter case, control bytes
# (echoed raw before); each refused naming the manifest's line, before any work.
bad_id() {  # bad_id NAME ID PATTERN
  printf 'case_id,input\nok,in/a.nrrd\n%s,in/b.nrrd\n' "$2" >"$work/$1.csv"
  err=$("$volmesh" batch "$work/$1.csv" --out "$work/bad" 2>&1); rc=$?
  [ $rc -eq 65 ] && grep -Eq -- "$1.csv:3: $3" <<<"$err" || fail "case id $1: exit $rc: $(cat -v <<<"$err")"
  LC_ALL=C grep -q $'[\x01-\x08\x0b-\x1f\x7f]' <<<"$err" && fail "case id $1: raw control bytes: $(cat -v <<<"$err")"
}
bad_id summary_csv summary.csv "case_id summary.csv is taken by the run's summary"
bad_id summary_json SUMMARY.json "case_id SUMMARY.json is taken by the run's summary"
bad_id summary summary "case_id summary is taken"
bad_id hidden .tmp-1-x "case_id .tmp-1-x must not start with '.'"
bad_id dotdot .. "case_id \\.\\. must not start with '.'"
bad_id slash a/b 'case_id "a/b" must be letters'
bad_id control $'x\x1b[2Jy' 'case_id "x\\x1b\[2Jy" must be letters'
bad_id letter_case OK "case_id OK and ok \(line 2\) differ only in letter case"
mkdir "$work/summary_folder"
cp "$work/in/a.nrrd" "$work/summary_folder/summary.nrrd"
err=$("$volmesh" batch "$work/summary_folder" --out "$work/bad" 2>&1); rc=$?
[ $rc -eq 65 ] && grep -q "summary.nrrd: its name makes no valid case id: case_id summary is taken" <<<"$err" || fail "folder with summary.nrrd: exit $rc: $err"
# Options that set an output or the report would have every case write one file (./x.vtu, each case
# overwriting the last): refused among the run-wide options (64) and a case's own (65, naming the line).
for args in "-o x.vtu" "--output=x.vtu" "-ox.vtu" "--report r.json"; do
  err=$(cd "$work" && "$volmesh" batch "$work/cases.csv" --out "$work/bad" -- $args 2>&1); rc=$?
  [ $rc -eq 64 ] && grep -q "batch: ${args%% *} among the options for every case would have each case write the same file" <<<"$err" || fail "-- $args: exit $rc: $err"
done
[ -z "$(cd "$work" && ls x.vtu* r.json 2>/dev/null)" ] || fail "run-wide output options wrote $(cd "$work" && ls x.vtu* r.json)"
# A surface pattern's files are known only after the meshing, and batch resumes by the outputs' names.
err=$("$volmesh" batch "$work/cases.csv" --out "$work/bad" -o 'surf_{label}.stl' 2>&1); rc=$?
[ $rc -eq 64 ] && grep -q "batch: output surf_{label}.stl is a surface pattern" <<<"$err" || fail "batch -o pattern: exit $rc: $err"
printf 'case_id,input,options\nok,in/a.nrrd,\nout,in/b.nrrd,--preset coarse -o x.vtu\n' >"$work/case_output.csv"
printf 'case_id,input,report\nout,in/b.nrrd,r.json\n' >"$work/case_report.csv"
err=$("$volmesh" batch "$work/case_output.csv" --out "$work/bad" 2>&1); rc=$?
[ $rc -eq 65 ] && grep -q "case_output.csv:3: option -o is not for a case" <<<"$err" || fail "a case's -o: exit $rc: $err"
err=$("$volmesh" batch "$work/case_report.csv" --out "$work/bad" 2>&1); rc=$?
[ $rc -eq 65 ] && grep -q "case_report.csv:2: option --report is not for a case" <<<"$err" || fail "a case's report column: exit $rc: $err"
[ ! -e "$work/bad" ] || fail "a refused manifest created the output folder"
finish
