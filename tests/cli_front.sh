#!/usr/bin/env bash
# volmesh mesh as a person at a terminal uses it: progress (bar on a terminal, lines in a log), --quiet,
# --json, the report beside the mesh, presets, forced formats, tissue tables, every output format, exit
# codes, and Ctrl-C / SIGTERM leaving no output.
set -u
volmesh=$1
data=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
source "$(dirname "$0")/cli_lib.sh"
make_labels "$work/balls.nrrd"

# Not a terminal: plain progress lines on stderr, one per stage end at least; the summary on stdout; the
# report written beside the first output.
"$volmesh" mesh "$work/balls.nrrd" -o "$work/plain.vtu" >"$work/plain.out" 2>"$work/plain.err" || fail "plain run: exit $?"
for stage in read oracle refine pump write; do
  grep -Eq "^volmesh: \[ *[0-9.]+ s\] $stage 100%" "$work/plain.err" || fail "no final progress line for $stage: $(head -c 600 "$work/plain.err")"
done
grep -q $'\r' "$work/plain.err" && fail "carriage returns in a log"
grep -q "^valid: yes" "$work/plain.out" || fail "summary missing on stdout"
[ -s "$work/plain.report.json" ] || fail "no report beside the mesh (plain.report.json)"

# The report: version, input digest and geometry, parameters as given, criteria as used, memory, quality.
sha=$(sha256sum "$work/balls.nrrd" | cut -d' ' -f1)
python3 - "$work/plain.report.json" "$sha" <<'PY' || fail "report content"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["volmesh_version"] and r["input_sha256"] == sys.argv[2], (r["volmesh_version"], r["input_sha256"])
g = r["input_geometry"]
assert g["size"] == [24, 24, 24] and g["origin_mm"] == [10, -20, 30] and g["frame"] == "LPS", g
assert abs(g["direction"][1][0] - 0.6) < 1e-9, g["direction"]
p = r["parameters"]
assert p["kind"] == "labels" and p["preset"] == "default" and p["outputs"][0].endswith("plain.vtu") and p["pump"] is True, p
assert abs(r["criteria"]["facet_size_mm"] - 1.5) < 1e-9 and r["peak_rss_mib"] > 1 and r["warnings"] == [], r
assert sum(r["quality"]["histograms"]["radius_ratio"]["counts"]) == r["tets"], r["quality"]
assert set(r["check"]["labels"]) == {"1", "2"}, r["check"]["labels"]
assert all(r["seconds"][s] is not None for s in ("read", "oracle", "refine", "pump", "write")), r["seconds"]
PY

# --quiet: nothing on either stream; --json: the report on stdout, and only that.
out=$("$volmesh" mesh "$work/balls.nrrd" -o "$work/quiet.msh" --quiet 2>&1) || fail "quiet run: exit $?"
[ -z "$out" ] || fail "--quiet printed: $out"
[ -s "$work/quiet.msh" ] && [ -s "$work/quiet.report.json" ] || fail "--quiet: outputs missing"
"$volmesh" mesh "$work/balls.nrrd" -o "$work/j.vtu" --json --report "$work/elsewhere.json" 2>/dev/null >"$work/j.out" || fail "json run: exit $?"
python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); assert r["tets"] > 100' "$work/j.out" || fail "--json stdout is not the report"
[ -s "$work/elsewhere.json" ] && [ ! -e "$work/j.report.json" ] || fail "--report FILE: report not (only) at FILE"

# A terminal gets a redrawn bar (script(1) gives the command a pseudo-terminal).
if command -v script >/dev/null; then
  script -qec "'$volmesh' mesh '$work/balls.nrrd' -o '$work/tty.vtu'" /dev/null >"$work/tty.out" 2>&1 || fail "tty run: exit $?"
  grep -q $'\r' "$work/tty.out" && grep -Eq 'refine +\[#+' "$work/tty.out" || fail "no progress bar on a terminal: $(head -c 300 "$work/tty.out" | cat -v)"
else
  fail "script(1) missing (package bsdutils)"
fi

# No tuning: the bundled liver label map with no option is a valid mesh (every label's surface closed and
# manifold) of a size a solver takes; with the spacing alone as a guide it had 1.3M tets, and below a
# voxel of facet distance non-manifold interface edges.
"$volmesh" mesh "$data/liver.inr.gz" -o "$work/liver.vtu" --quiet || fail "liver with defaults: exit $?"
python3 - "$work/liver.report.json" <<'PY' || fail "liver with defaults"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["check"]["ok"] and r["warnings"] == [], (r["check"].get("findings"), r["warnings"])
assert 20000 < r["tets"] < 300000 and r["quality"]["min_dihedral_deg"] > 5, (r["tets"], r["quality"]["min_dihedral_deg"])
assert all(t["euler_characteristic"] == 2 * t["components"] for t in r["check"]["labels"].values()), r["check"]["labels"]
PY

# Presets: coarse < default < fine in tets; an explicit size (or volume tolerance) still wins over the preset.
for p in coarse default fine; do
  "$volmesh" mesh "$work/balls.nrrd" -o "$work/$p.vtu" --preset $p --no-pump --quiet || fail "preset $p: exit $?"
done
python3 - "$work" <<'PY' || fail "presets do not order the sizes"
import json, sys
r = {p: json.load(open(f"{sys.argv[1]}/{p}.report.json")) for p in ("coarse", "default", "fine")}
t = {p: r[p]["tets"] for p in r}
assert t["coarse"] < t["default"] < t["fine"], t
# the volume tolerance goes with the preset's facet distance
v = {p: r[p]["volume_guard"]["tolerance"] for p in r}
assert v == {"coarse": 0.02, "default": 0.01, "fine": 0.0075}, v
PY
"$volmesh" mesh "$work/balls.nrrd" -o "$work/fixed.vtu" --preset fine --facet-size 2.5 --quiet || fail "preset + size: exit $?"
[ "$(json_get "$work/fixed.report.json" 'r["criteria"]["facet_size_mm"]')" = "2.5" ] || fail "--facet-size did not win over --preset"
"$volmesh" mesh "$work/balls.nrrd" -o "$work/fixed-volume.vtu" --preset coarse --volume-tolerance 0.03 --no-pump --quiet || fail "preset + volume tolerance: exit $?"
[ "$(json_get "$work/fixed-volume.report.json" 'r["volume_guard"]["tolerance"]')" = "0.03" ] || fail "--volume-tolerance did not win over --preset"

# The sparse (OpenVDB) oracle answers as the dense one does (oracle_vdb's tests), but it gives other
# surface seeds (22 points here against the dense oracle's 2), so the first sample and the mesh differ;
# the shape does not: same topology per label, volumes within 1%. The sparse oracle has no component
# census yet (Oracle::component_census), so no volume guard: the dense run is compared without it.
"$volmesh" mesh "$work/balls.nrrd" -o "$work/sparse.msh" --sparse on --quiet || fail "--sparse on: exit $?"
"$volmesh" mesh "$work/balls.nrrd" -o "$work/dense.msh" --sparse off --volume-tolerance 0 --quiet || fail "--sparse off: exit $?"
python3 - "$work/sparse.report.json" "$work/dense.report.json" <<'PY' || fail "--sparse on and off: different shapes"
import json, sys
s, d = (json.load(open(f))["check"] for f in sys.argv[1:])
assert s["ok"] and d["ok"] and s["labels"].keys() == d["labels"].keys(), (s, d)
for label, t in d["labels"].items():
    u = s["labels"][label]
    assert u["euler_characteristic"] == t["euler_characteristic"] and abs(u["volume_mm3"] - t["volume_mm3"]) < 0.01 * t["volume_mm3"], (label, u, t)
PY
[ "$(json_get "$work/sparse.report.json" 'r["oracle"]')" = "sparse (OpenVDB)" ] || fail "report does not say the oracle was sparse"
[ "$(json_get "$work/plain.report.json" 'r["oracle"]')" = "dense" ] || fail "small image: --sparse auto did not stay dense"

# An OpenVDB file (volmesh convert) is meshed straight from the sparse grid: same shape as the image.
"$volmesh" convert "$work/balls.nrrd" "$work/balls.vdb" || fail "convert to .vdb: exit $?"
"$volmesh" mesh "$work/balls.vdb" -o "$work/vdb.msh" --quiet || fail "mesh a .vdb: exit $?"
python3 - "$work/vdb.report.json" "$work/dense.report.json" <<'PY' || fail ".vdb input: different shape"
import json, sys
v, d = (json.load(open(f)) for f in sys.argv[1:])
assert v["oracle"] == "sparse (OpenVDB)" and v["input_geometry"]["spacing_mm"] == [1, 1, 1] and v["check"]["ok"], v["input_geometry"]
for label, t in d["check"]["labels"].items():
    u = v["check"]["labels"][label]
    assert u["euler_characteristic"] == t["euler_characteristic"] and abs(u["volume_mm3"] - t["volume_mm3"]) < 0.01 * t["volume_mm3"], (label, u, t)
PY
err=$("$volmesh" mesh "$work/balls.vdb" --iso 0.5 -o "$work/x.vtu" 2>&1); [ $? -eq 64 ] && grep -q "label grid" <<<"$err" || fail ".vdb label grid with --iso: $err"
# volmesh info on the grid: the same voxels per label as the image it came from, over its active box.
"$volmesh" info "$work/balls.vdb" --json >"$work/info_vdb.json" && "$volmesh" info "$work/balls.nrrd" --json >"$work/info_nrrd.json" \
  || fail "info on .vdb / .nrrd: exit $?"
python3 - "$work/info_vdb.json" "$work/info_nrrd.json" <<'PY' || fail "info on a .vdb"
import json, sys
v, d = (json.load(open(f)) for f in sys.argv[1:])
count = lambda r: {l["label"]: l["voxels"] for l in r["labels"] if l["label"] != 0}
assert v["format"] == "OpenVDB" and v["label_map"] and count(v) == count(d), (count(v), count(d))
assert all(l["components"] is None for l in v["labels"] if l["label"] != 0) and v["spacing_mm"] == d["spacing_mm"], v["labels"]
PY

# Every output format from its extension, and forced Gmsh variants.
"$volmesh" mesh "$work/balls.nrrd" --quiet --no-pump -o "$work/all.vtu" -o "$work/all.vtk" -o "$work/all.msh" -o "$work/all.mesh" \
  -o "$work/all.inp" -o "$work/all.stl" -o "$work/all.ply" || fail "all formats: exit $?"
for f in all.vtu all.faces.vtu all.vtk all.msh all.mesh all.inp all.stl all.ply; do [ -s "$work/$f" ] || fail "format: $f missing"; done
/usr/bin/python3 - "$work/all.vtk" "$(json_get "$work/all.report.json" 'r["tets"]')" <<'PY' || fail "legacy .vtk not read back by VTK"
import sys
from vtkmodules.vtkIOLegacy import vtkUnstructuredGridReader
reader = vtkUnstructuredGridReader()
reader.SetFileName(sys.argv[1])
reader.ReadAllScalarsOn()
reader.ReadAllFieldsOn()
reader.Update()
grid = reader.GetOutput()
labels = grid.GetCellData().GetArray("Label")
assert grid.GetNumberOfCells() == int(sys.argv[2]) and labels is not None, (grid.GetNumberOfCells(), sys.argv[2])
assert {int(labels.GetValue(i)) for i in range(labels.GetNumberOfValues())} == {1, 2}
assert all(grid.GetCellType(i) == 10 for i in range(grid.GetNumberOfCells()))  # VTK_TETRA
PY
"$volmesh" mesh "$work/balls.nrrd" --quiet --no-pump -o "$work/v22.msh" --format msh22 || fail "msh22: exit $?"
[ "$(sed -n 2p "$work/v22.msh" | cut -d' ' -f1)" = "2.2" ] || fail "--format msh22 wrote $(sed -n 2p "$work/v22.msh")"
"$volmesh" mesh "$work/balls.nrrd" --quiet --no-pump -o "$work/bin.msh" --format msh41-binary || fail "msh41-binary: exit $?"
[ "$(sed -n 2p "$work/bin.msh" | cut -d' ' -f1,2 | tr -d '\r')" = "4.1 1" ] || fail "--format msh41-binary wrote $(sed -n 2p "$work/bin.msh")"
# The .vtu for 3D Slicer: both files with the string field data SPACE = LPS, which the default leaves out.
"$volmesh" mesh "$work/balls.nrrd" --quiet --no-pump -o "$work/slicer.vtu" --format vtu-slicer || fail "vtu-slicer: exit $?"
for f in slicer.vtu slicer.faces.vtu all.vtu all.faces.vtu; do
  case $f in slicer*) want=1 ;; *) want=0 ;; esac
  [ "$(grep -ac '<Array type="String" Name="SPACE"' "$work/$f")" = "$want" ] || fail "$f: SPACE field data not $want times"
done

# Tissue tables: select and name labels (Slicer colour-table lines accepted).
printf '# label name r g b a\n2 tumour 255 0 0 255\n' >"$work/tissues.txt"
"$volmesh" mesh "$work/balls.nrrd" --quiet --no-pump --tissues "$work/tissues.txt" -o "$work/t.msh" || fail "tissues: exit $?"
grep -q '"tumour"' "$work/t.msh" || fail "tissue name not in the physical names"
[ "$(json_get "$work/t.report.json" 'sorted(r["check"]["labels"])')" = "['2']" ] || fail "tissues file did not select label 2 only"

# Exit codes, one line naming the problem, and no file left behind.
mkdir "$work/refused"
head -c 200 "$work/balls.nrrd" >"$work/truncated.nrrd"
# A float image as .vdb: a grey-level grid, which needs --iso.
python3 - "$work/grey.nrrd" <<'PY'
import struct, sys
with open(sys.argv[1], "wb") as f:
    f.write(b"NRRD0004\ntype: float\ndimension: 3\nsizes: 4 4 4\nspacings: 1 1 1\nencoding: raw\nendian: little\n\n")
    f.write(struct.pack("<64f", *[float((i % 4) + (i // 4 % 4) + (i // 16)) for i in range(64)]))
PY
"$volmesh" convert "$work/grey.nrrd" "$work/grey.vdb" || fail "convert a float image to .vdb: exit $?"
printf '2 tumour\nx y\n' >"$work/bad_tissues.txt"
expect_refused missing-input 66 "missing.nrrd" -- mesh "$work/missing.nrrd" -o "$work/refused/x.vtu"
expect_refused truncated-input 65 "truncated.nrrd" -- mesh "$work/truncated.nrrd" -o "$work/refused/x.vtu"
expect_refused no-folder 73 "does not exist" -- mesh "$work/balls.nrrd" -o "$work/refused/no/x.vtu"
expect_refused bad-preset 64 "preset" -- mesh "$work/balls.nrrd" --preset huge -o "$work/refused/x.vtu"
expect_refused unmatched-format 64 "no output ends in .msh" -- mesh "$work/balls.nrrd" --format msh22 -o "$work/refused/x.vtu"
expect_refused bad-format 64 "expected vtu" -- mesh "$work/balls.nrrd" --format obj -o "$work/refused/x.vtu"
expect_refused bad-tissues 65 "bad_tissues.txt:2" -- mesh "$work/balls.nrrd" --tissues "$work/bad_tissues.txt" -o "$work/refused/x.vtu"
expect_refused missing-tissues 66 "nothere.txt" -- mesh "$work/balls.nrrd" --tissues "$work/nothere.txt" -o "$work/refused/x.vtu"
expect_refused convert-format 64 "cannot write this image format" -- convert "$work/balls.nrrd" "$work/refused/x.obj"
expect_refused convert-missing 66 "missing.nrrd" -- convert "$work/missing.nrrd" "$work/refused/x.vdb"
expect_refused vdb-no-iso 64 "^volmesh: error: --iso .*grey-level" -- mesh "$work/grey.vdb" -o "$work/refused/x.vtu"
expect_refused bad-threads 64 "threads" -- mesh "$work/balls.nrrd" --threads -2 -o "$work/refused/x.vtu"

# Ctrl-C and SIGTERM during refinement: exit 130 soon after, no output, no temporary, no report.
for sig in INT TERM; do
  mkdir -p "$work/sig$sig"
  # The skull at 2 mm: reading and the oracle take 0.02 s, refinement 4 s or more on 2 cores (--preset fine
  # now meshes in 1.5 s in all, too little to be stopped half-way).
  "$volmesh" mesh "$data/skull_2.9.inr" --iso 2.9 --facet-size 2 --facet-distance 0.5 --cell-size 2 --radius-edge 2 \
    -o "$work/sig$sig/s.vtu" -o "$work/sig$sig/s.msh" 2>"$work/sig$sig.err" &
  pid=$!
  sleep 1.5  # mid-refinement
  kill -0 $pid 2>/dev/null || fail "SIG$sig: the run ended before the signal (too fast to test)"
  kill -$sig $pid
  start=$(date +%s)
  wait $pid; rc=$?
  [ $rc -eq 130 ] || fail "SIG$sig: exit $rc, expected 130: $(tail -2 "$work/sig$sig.err")"
  [ $(( $(date +%s) - start )) -le 10 ] || fail "SIG$sig: took more than 10 s to stop"
  [ -z "$(ls -A "$work/sig$sig")" ] || fail "SIG$sig: left files: $(ls -A "$work/sig$sig")"
  grep -q "cancel" "$work/sig$sig.err" || fail "SIG$sig: no message: $(tail -1 "$work/sig$sig.err")"
done
finish
