#!/usr/bin/env bash
# The Snakemake workflow runs 3 small cases with snakemake -j 2, writes each case's mesh and report and the
# summary; a second run has nothing to do. The SLURM profile parses as Snakemake profile YAML.
set -u
volmesh=$(realpath "$1")
source_dir=$(realpath "$2")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
source "$(dirname "$0")/cli_lib.sh"
command -v snakemake >/dev/null || { fail "snakemake missing (Debian package snakemake)"; finish; }
mkdir "$work/in"
for r in 7 8 9; do make_labels "$work/in/r$r.nrrd" $r; done
printf 'case_id,input,labels\nr7,in/r7.nrrd,\nr8,in/r8.nrrd,1\nr9,in/r9.nrrd,"1,2"\n' >"$work/cases.csv"
run() {
  snakemake -s "$source_dir/pipelines/workflow/Snakefile" -d "$work" -j 2 \
    --config manifest="$work/cases.csv" out="$work/runs" volmesh="$volmesh" args="--preset coarse --no-pump" "$@"
}
run >"$work/run1.log" 2>&1 || fail "snakemake -j 2: exit $?: $(tail -5 "$work/run1.log")"
for c in r7 r8 r9; do [ -s "$work/runs/$c/mesh.vtu" ] && [ -s "$work/runs/$c/report.json" ] || fail "$c: outputs missing"; done
python3 - "$work/runs" <<'PY' || fail "summary.csv"
import csv, json, sys
rows = list(csv.DictReader(open(f"{sys.argv[1]}/summary.csv")))
assert [r["case_id"] for r in rows] == ["r7", "r8", "r9"] and all(r["valid"] == "yes" and int(r["tets"]) > 50 for r in rows), rows
assert json.load(open(f"{sys.argv[1]}/r8/report.json"))["parameters"]["labels"] == [1]
assert json.load(open(f"{sys.argv[1]}/r9/report.json"))["parameters"]["preset"] == "coarse"
PY
run >"$work/run2.log" 2>&1 || fail "second run: exit $?"
grep -q "Nothing to be done" "$work/run2.log" || fail "second run did work: $(tail -5 "$work/run2.log")"
/usr/bin/python3 - "$source_dir/pipelines/workflow/profiles/slurm/config.yaml" <<'PY' || fail "SLURM profile"
import sys
import yaml
p = yaml.safe_load(open(sys.argv[1]))
assert p["cluster"].startswith("mkdir -p slurm-logs && sbatch") and "{threads}" in p["cluster"] and p["keep-going"] is True, p
PY
bash -n "$source_dir/pipelines/slurm/volmesh-array.sbatch" || fail "the SLURM array script does not parse"
finish
