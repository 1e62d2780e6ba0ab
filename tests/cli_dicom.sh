#!/usr/bin/env bash
# DICOM series end to end, the patient's geometry first: a regular series meshes where the patient is; a
# tilted one or one with a slice missing is refused in one line naming the problem and leaves no output;
# with --dicom-resample, the tilted series meshes to the same ball, in the same place.
set -u
volmesh=$1
write_dicom=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
source "$(dirname "$0")/cli_lib.sh"

for mode in regular tilt missing; do "$write_dicom" "$work/$mode" "$mode" || fail "write_test_dicom $mode"; done

# ball_check MESH.mesh: the meshed ball is the phantom's (radius 6 mm at (3, -4, 20) mm): volume within 6% (the
# inscribed polyhedron of about 400 vertices has 4-5% less),
# centroid within 0.3 mm.
ball_check() {
  python3 - "$1" <<'PY'
import math, sys
lines = open(sys.argv[1]).read().split("\n")
def section(name):
    i = lines.index(name)
    count = int(lines[i + 1])
    return [list(map(float, l.split())) for l in lines[i + 2:i + 2 + count]]
points, tets = section("Vertices"), section("Tetrahedra")
volume, centroid = 0.0, [0.0, 0.0, 0.0]
for t in tets:
    a, b, c, d = (points[int(v) - 1][:3] for v in t[:4])
    u, v, w = ([q[i] - a[i] for i in range(3)] for q in (b, c, d))
    vol = abs(u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0])) / 6
    volume += vol
    for i in range(3): centroid[i] += vol * (a[i] + b[i] + c[i] + d[i]) / 4
centroid = [x / volume for x in centroid]
true = 4 / 3 * math.pi * 6 ** 3
off = math.dist(centroid, (3, -4, 20))
assert abs(volume - true) < 0.06 * true and off < 0.3, (volume, true, centroid)
PY
}

"$volmesh" mesh "$work/regular" --iso 0 -o "$work/regular.mesh" --report "$work/regular.json" >/dev/null || fail "regular: exit $?"
ball_check "$work/regular.mesh" || fail "regular: not the phantom's ball"
[ "$(json_get "$work/regular.json" 'r["input_resampled"]')" = None ] || fail "regular: reported as resampled"

mkdir -p "$work/refused"
expect_refused "tilt" 65 "gantry tilt 20 deg.*--dicom-resample" -- mesh "$work/tilt" --iso 0 -o "$work/refused/t.mesh"
expect_refused "missing slice" 65 "1 slice missing between .*slice00006.dcm.*slice00008.dcm.*1\.5 mm apart" -- mesh "$work/missing" --iso 0 -o "$work/refused/m.mesh"
expect_refused "info tilt" 65 "gantry tilt" -- info "$work/tilt"
expect_refused "convert tilt" 65 "gantry tilt" -- convert "$work/tilt" "$work/refused/t.nrrd"

"$volmesh" mesh "$work/tilt" --iso 0 --dicom-resample -o "$work/tilt.mesh" --report "$work/tilt.json" >/dev/null || fail "tilt resampled: exit $?"
ball_check "$work/tilt.mesh" || fail "tilt resampled: not the phantom's ball"
json_get "$work/tilt.json" 'r["input_resampled"]' | grep -q "gantry tilt 20 deg" || fail "tilt resampled: not in the report"
[ "$(json_get "$work/tilt.json" 'r["parameters"]["dicom_resample"]')" = True ] || fail "tilt resampled: option not in the report"
"$volmesh" info "$work/tilt" --dicom-resample | grep -q "^resampled: .*gantry tilt" || fail "info --dicom-resample: no resampled line"
"$volmesh" convert "$work/missing" "$work/missing.nrrd" --dicom-resample || fail "convert --dicom-resample: exit $?"
"$volmesh" info "$work/missing.nrrd" | grep -q "28 x 28 x 16" || fail "missing slice resampled: not 16 slices: $("$volmesh" info "$work/missing.nrrd")"
finish
