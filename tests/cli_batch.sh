#!/usr/bin/env bash
# volmesh batch: a manifest of 4 cases with one corrupt gives 3 meshes and one failure in the summary; a
# rerun does no work; a case killed with kill -9 half-way leaves nothing that looks finished and the rerun
# completes it; a folder of images is a manifest too; a SLURM-style single case writes no summary.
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

"$volmesh" batch "$work/cases.csv" --out "$work/run" --jobs 2 -- --facet-angle 25 >"$work/run1.out" 2>&1; rc=$?
[ $rc -eq 1 ] || fail "first run: exit $rc, expected 1 (one case failed): $(cat "$work/run1.out")"
for c in alpha beta gamma; do
  for f in mesh.vtu mesh.faces.vtu report.json log.txt done.json; do [ -s "$work/run/$c/$f" ] || fail "$c: $f missing"; done
done
[ -e "$work/run/broken/mesh.vtu" ] || [ -e "$work/run/broken/done.json" ] && fail "broken: looks finished"
python3 - "$work/run" <<'PY' || fail "summary after the first run"
import csv, json, sys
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
PY

# Rerun: nothing redone (the finished cases are skipped, their files untouched); the broken one fails again.
before=$(stat -c %Y "$work/run/alpha/mesh.vtu" "$work/run/beta/report.json")
sleep 1
"$volmesh" batch "$work/cases.csv" --out "$work/run" --jobs 2 -- --facet-angle 25 >"$work/run2.out" 2>&1; rc=$?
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
setsid "$volmesh" batch "$work/slow.csv" --out "$work/slow" -- --preset fine >/dev/null 2>&1 &
leader=$!
sleep 1.5  # the case reads and builds its oracle in 0.1 s and refines for 2-3 s: this is mid-refinement
pgrep -f "mesh $data/skull_2.9.inr" >/dev/null || fail "kill test: the case was not running any more (too fast to test)"
kill -9 -- -$leader
wait $leader 2>/dev/null
sleep 0.5
for f in mesh.vtu mesh.faces.vtu report.json done.json; do [ -e "$work/slow/skull/$f" ] && fail "after kill -9: $f exists"; done
"$volmesh" batch "$work/slow.csv" --out "$work/slow" -- --preset coarse >/dev/null 2>&1 || fail "rerun after kill -9: exit $?"
[ -s "$work/slow/skull/done.json" ] && [ -s "$work/slow/skull/mesh.vtu" ] || fail "rerun after kill -9 did not complete the case"
[ -z "$(find "$work/slow" -name '.tmp-*')" ] || fail "temporaries left: $(find "$work/slow" -name '.tmp-*')"

# --timeout: a case running too long is stopped cleanly (no output) and marked failed, the run goes on.
"$volmesh" batch "$work/slow.csv" --out "$work/timeout" --timeout 1 -- --preset fine >/dev/null 2>&1; rc=$?
[ $rc -eq 1 ] || fail "--timeout: exit $rc, expected 1"
grep -q "timed out after 1 s" "$work/timeout/summary.csv" || fail "--timeout: not in the summary: $(cat "$work/timeout/summary.csv")"
[ ! -e "$work/timeout/skull/mesh.vtu" ] && [ ! -e "$work/timeout/skull/done.json" ] || fail "--timeout: the stopped case left outputs"

# A folder is a manifest: one case per matching image, named after the file.
"$volmesh" batch "$work/in" --pattern 'a.nrrd' --pattern 'c.*' --out "$work/folder" -o mesh.msh >/dev/null 2>&1 || fail "folder: exit $?"
[ -s "$work/folder/a/mesh.msh" ] && [ -s "$work/folder/c/mesh.msh" ] && [ ! -e "$work/folder/b" ] || fail "folder cases: $(ls "$work/folder")"

# One case of a spread run (a SLURM array task): that case only, no summary; then the whole manifest
# once more writes the summary and skips it.
"$volmesh" batch "$work/cases.csv" --out "$work/array" --case-index 2 >/dev/null 2>&1 || fail "--case-index 2: exit $?"
[ -s "$work/array/beta/done.json" ] && [ ! -e "$work/array/alpha" ] && [ ! -e "$work/array/summary.csv" ] || fail "--case-index ran other cases or wrote a summary"
"$volmesh" batch "$work/cases.csv" --out "$work/array" --case-index 5 >/dev/null 2>&1; [ $? -eq 64 ] || fail "--case-index 5 of 4 not refused"

# Bad manifests: one line naming the file (and line), exit 65 / 66.
printf 'case_id,image\nx,a.nrrd\n' >"$work/nohdr.csv"
printf 'case_id,input\nx,a.nrrd\nx,b.nrrd\n' >"$work/dup.csv"
err=$("$volmesh" batch "$work/nohdr.csv" --out "$work/bad" 2>&1); rc=$?
[ $rc -eq 65 ] && grep -q "nohdr.csv:1" <<<"$err" || fail "no input column: exit $rc: $err"
err=$("$volmesh" batch "$work/dup.csv" --out "$work/bad" 2>&1); rc=$?
[ $rc -eq 65 ] && grep -q "dup.csv:3.*twice" <<<"$err" || fail "duplicate id: exit $rc: $err"
err=$("$volmesh" batch "$work/none.csv" --out "$work/bad" 2>&1); rc=$?
[ $rc -eq 66 ] || fail "missing manifest: exit $rc: $err"
[ ! -e "$work/bad" ] || fail "a refused manifest created the output folder"
finish
