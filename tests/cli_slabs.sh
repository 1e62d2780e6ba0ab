#!/usr/bin/env bash
# volmesh mesh --sparse stream: a NRRD or MetaImage file read slab by slab into the sparse oracle gives the
# mesh the sparse oracle of the whole image gives (grey level and labels, big-endian and detached data); a
# file cut short, options that need the whole image and formats that cannot be streamed are refused in one
# line, leaving no output.
set -u
volmesh=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
source "$(dirname "$0")/cli_lib.sh"
python3 - "$work" <<'PY'
import math, struct, sys
work = sys.argv[1]
n = 40
grey, labels = [], bytearray()
for k in range(n):
    for j in range(n):
        for i in range(n):
            d = math.dist((i, j, k), (19.3, 20.1, 18.7))
            noise = ((i * 73 + j * 151 + k * 283) % 17) - 8
            grey.append(int(1000 - 60 * d + noise))  # a bright ball, above 300 within about 11.7 voxels
            labels.append(2 if d < 5 else 1 if d < 12 else 0)
head = (f"NRRD0004\ntype: short\ndimension: 3\nspace: left-posterior-superior\nsizes: {n} {n} {n}\n"
        "space directions: (0.8,0.6,0) (-0.6,0.8,0) (0,0,0.9)\nspace origin: (10,-20,30)\n")
data = struct.pack(f">{len(grey)}h", *grey)
open(f"{work}/ct.nrrd", "wb").write((head + "endian: big\nencoding: raw\n\n").encode() + data)
open(f"{work}/cut.nrrd", "wb").write((head + "endian: big\nencoding: raw\n\n").encode() + data[: len(data) // 2])
open(f"{work}/ct.raw", "wb").write(struct.pack(f"<{len(grey)}h", *grey))
open(f"{work}/detached.nhdr", "w").write(head + "endian: little\nencoding: raw\ndata file: ct.raw\n\n")
open(f"{work}/labels.mha", "wb").write((f"ObjectType = Image\nNDims = 3\nDimSize = {n} {n} {n}\nElementSpacing = 0.7 0.7 1.1\n"
                                        "ElementType = MET_UCHAR\nElementDataFile = LOCAL\n").encode() + bytes(labels))
PY

for input in ct.nrrd detached.nhdr; do
  for mode in on stream; do
    "$volmesh" mesh "$work/$input" --iso 300 --preset coarse --sparse $mode -o "$work/$input.$mode.vtu" --quiet || fail "$input --sparse $mode: exit $?"
  done
  cmp -s "$work/$input.on.vtu" "$work/$input.stream.vtu" || fail "$input: the streamed oracle gave another mesh than the sparse one"
  [ "$(json_get "$work/$input.stream.report.json" 'r["oracle"]')" = "sparse (OpenVDB), read in slabs" ] || fail "$input: report oracle $(json_get "$work/$input.stream.report.json" 'r["oracle"]')"
  [ "$(json_get "$work/$input.stream.report.json" 'r["check"]["ok"]')" = True ] || fail "$input: streamed mesh not valid"
done
cmp -s "$work/ct.nrrd.stream.vtu" "$work/detached.nhdr.stream.vtu" || fail "big-endian attached and little-endian detached data gave different meshes"
for mode in on stream; do
  "$volmesh" mesh "$work/labels.mha" --preset coarse --sparse $mode -o "$work/labels.$mode.vtu" --quiet || fail "labels --sparse $mode: exit $?"
done
cmp -s "$work/labels.on.vtu" "$work/labels.stream.vtu" || fail "labels: the streamed oracle gave another mesh than the sparse one"
[ "$(json_get "$work/labels.stream.report.json" 'sorted(r["check"]["labels"].keys())')" = "['1', '2']" ] || fail "labels: $(json_get "$work/labels.stream.report.json" 'r["check"]["labels"].keys()')"

# Refused in one line, no output written.
expect_stream_refused() {  # NAME EXIT PATTERN ARGS...
  local name=$1 code=$2 pattern=$3
  shift 3
  err=$("$volmesh" mesh "$@" --sparse stream -o "$work/$name.vtu" 2>&1 >/dev/null); rc=$?
  [ $rc -eq "$code" ] && grep -q -- "$pattern" <<<"$err" && [ "$(wc -l <<<"$err")" -eq 1 ] || fail "$name: exit $rc: $err"
  left=$(ls -a "$work" | grep -E "^$name[.](vtu|faces|report)|^[.]tmp")
  [ -z "$left" ] || fail "$name: left $left"
}
expect_stream_refused cut 65 "cut.nrrd: data ends at slice 20 of 40" "$work/cut.nrrd" --iso 300
expect_stream_refused smooth 64 "is not available when the image is read in slabs" "$work/labels.mha" --smooth 1
"$volmesh" convert "$work/labels.mha" "$work/labels.nii.gz" >/dev/null 2>&1 || fail "convert to NIfTI: exit $?"
expect_stream_refused nifti 64 "labels.nii.gz cannot be read in slabs" "$work/labels.nii.gz"
finish
