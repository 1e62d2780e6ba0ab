#!/usr/bin/env bash
# Inputs that are not what they claim (issue 15): a FIFO, a device or a socket for an input, a size field,
# a tissues file or a DICOM folder holding one (refused in one line, never blocking); size fields that are
# not 3-D or lie elsewhere, per-label sizes for absent labels (refused naming the option); binary tissues
# files (no raw control byte on the terminal); running out of memory (the message names the file).
# Every command runs under `timeout`: before the fix a FIFO blocked forever, which here is exit 124.
set -u
volmesh=$1
slicer=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
source "$(dirname "$0")/cli_lib.sh"
make_labels "$work/balls.nrrd"
mkdir "$work/refused"

# refused NAME STATUS PATTERN -- COMMAND...: COMMAND exits STATUS within 20 s with one line on stderr
# matching PATTERN, no raw control byte in it, and leaves nothing in $work/refused.
refused() {
  local name=$1 status=$2 pattern=$3
  shift 4
  local err rc
  err=$(timeout 20 "$@" 2>&1 >/dev/null); rc=$?
  [ $rc -eq "$status" ] || fail "$name: exit $rc, expected $status$([ $rc -eq 124 ] && echo ': it blocked') ($err)"
  grep -Eq -- "$pattern" <<<"$err" || fail "$name: message lacks /$pattern/: $err"
  [ "$(grep -c . <<<"$err")" -le 1 ] || fail "$name: more than one line: $err"
  LC_ALL=C grep -q $'[\x01-\x08\x0b-\x1f\x7f]' <<<"$err" && fail "$name: raw control bytes in the message: $(cat -v <<<"$err")"
  [ -z "$(ls -A "$work/refused")" ] || fail "$name: left files: $(ls -A "$work/refused")"
}
out=$work/refused/x.vtu

# Row 18: what stat() says is not a file is refused before anything opens it (exit 66, naming it).
mkfifo "$work/p.nrrd" "$work/p.vdb" "$work/p.vtu" "$work/p.txt"
ln -s /dev/zero "$work/zero.nrrd"
python3 -c 'import socket, sys; socket.socket(socket.AF_UNIX).bind(sys.argv[1])' "$work/s.nrrd"
fifo="p.nrrd: is a named pipe \(FIFO\), not a regular file"
refused mesh-fifo 66 "$fifo" -- "$volmesh" mesh "$work/p.nrrd" -o "$out"
refused info-fifo 66 "$fifo" -- "$volmesh" info "$work/p.nrrd"
refused convert-fifo 66 "$fifo" -- "$volmesh" convert "$work/p.nrrd" "$work/refused/x.nrrd"
refused vdb-fifo 66 "p.vdb: is a named pipe" -- "$volmesh" mesh "$work/p.vdb" -o "$out"
refused info-vdb-fifo 66 "p.vdb: is a named pipe" -- "$volmesh" info "$work/p.vdb"
refused stats-fifo 66 "p.vtu: is a named pipe" -- "$volmesh" stats "$work/p.vtu"
refused device 66 "zero.nrrd: is a character device" -- "$volmesh" info "$work/zero.nrrd"
refused socket 66 "s.nrrd: is a socket" -- "$volmesh" mesh "$work/s.nrrd" -o "$out"
refused tissues-fifo 66 "p.txt: is a named pipe" -- "$volmesh" mesh "$work/balls.nrrd" --tissues "$work/p.txt" -o "$out"
refused size-field-fifo 66 "$fifo" -- "$volmesh" mesh "$work/balls.nrrd" --size-field "$work/p.nrrd" -o "$out"
refused facet-size-field-fifo 66 "$fifo" -- "$volmesh" mesh "$work/balls.nrrd" --facet-size-field "$work/p.nrrd" -o "$out"
refused slicer-fifo 66 "$fifo" -- "$slicer" --inputLabelMap "$work/p.nrrd" "$out"
mkdir "$work/dicom"
printf 'not a slice' >"$work/dicom/0001.dcm"
mkfifo "$work/dicom/0002.dcm"
refused dicom-fifo 66 "dicom/0002.dcm: is a named pipe \(FIFO\) in the folder" -- "$volmesh" mesh "$work/dicom" -o "$out"
refused info-dicom-fifo 66 "dicom/0002.dcm: is a named pipe" -- "$volmesh" info "$work/dicom"
# A detached header (NRRD, MetaImage) whose data file is a FIFO: refused by name, not read (it blocked).
printf 'NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\ndata file: pipe.raw\n' >"$work/detached.nhdr"
printf 'ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nElementDataFile = pipe.raw\n' >"$work/detached.mhd"
mkfifo "$work/pipe.raw"
refused nrrd-data-fifo 66 "pipe.raw: is a named pipe \(FIFO\)" -- "$volmesh" info "$work/detached.nhdr"
refused mhd-data-fifo 66 "pipe.raw: is a named pipe \(FIFO\)" -- "$volmesh" mesh "$work/detached.mhd" -o "$out"
# A symbolic link to a regular file is a file.
ln -s "$work/balls.nrrd" "$work/link.nrrd"
timeout 60 "$volmesh" mesh "$work/link.nrrd" -o "$work/link.vtu" --quiet || fail "a link to a regular file: exit $?"
refused stats-image-fifo 66 "$fifo" -- "$volmesh" stats "$work/link.vtu" --image "$work/p.nrrd"

# Row 25: a size field must be a 3-D image over the image. The test image's frame is rotated and offset
# (make_labels); the fields below are in that frame, with a constant 3 mm.
python3 - "$work" <<'PY'
import struct, sys
def field(name, sizes, origin, directions, space=True):
    n = 1
    for s in sizes: n *= s
    head = f"NRRD0004\ntype: float\ndimension: {len(sizes)}\nsizes: {' '.join(map(str, sizes))}\n"
    if space:
        head += "space: left-posterior-superior\nspace directions: " + " ".join("(%s)" % ",".join(map(str, d)) for d in directions)
        head += "\nspace origin: (%s)\n" % ",".join(map(str, origin))
    else:
        head += "spacings: 1 1\n"
    open(f"{sys.argv[1]}/{name}", "wb").write((head + "endian: little\nencoding: raw\n\n").encode() + struct.pack(f"<{n}f", *([3.0] * n)))
frame = [(0.8, 0.6, 0), (-0.6, 0.8, 0), (0, 0, 1)]
field("sf_same.nrrd", [24, 24, 24], (10, -20, 30), frame)
field("sf_half.nrrd", [24, 24, 24], (10 + 0.8 * 12, -20 + 0.6 * 12, 30), frame)  # shifted half the image along i
field("sf_far.nrrd", [24, 24, 24], (1000, 1000, 1000), frame)
field("sf_slice.nrrd", [24, 24, 1], (10, -20, 30), frame)
field("sf_2d.nrrd", [24, 24], None, None, space=False)
PY
refused size-field-2d 64 "^volmesh: error: --size-field .*sf_2d.nrrd is not a 3-D image \(24x24x1 voxels\)" -- "$volmesh" mesh "$work/balls.nrrd" --size-field "$work/sf_2d.nrrd" -o "$out"
refused size-field-slice 64 "^volmesh: error: --size-field .*sf_slice.nrrd is not a 3-D image" -- "$volmesh" mesh "$work/balls.nrrd" --size-field "$work/sf_slice.nrrd" -o "$out"
refused facet-size-field-2d 64 "^volmesh: error: --facet-size-field .*sf_2d.nrrd is not a 3-D image" -- "$volmesh" mesh "$work/balls.nrrd" --facet-size-field "$work/sf_2d.nrrd" -o "$out"
refused size-field-far 64 "^volmesh: error: --size-field .*sf_far.nrrd does not overlap the image .*balls.nrrd" -- "$volmesh" mesh "$work/balls.nrrd" --size-field "$work/sf_far.nrrd" -o "$out"
timeout 60 "$volmesh" mesh "$work/balls.nrrd" --size-field "$work/sf_half.nrrd" -o "$work/half.vtu" >/dev/null 2>"$work/half.err" || fail "half-covering size field: exit $?"
grep -q "warning: the size field .*sf_half.nrrd covers only part (about 50%) of the image" "$work/half.err" || fail "half-covering size field: no warning: $(cat "$work/half.err")"
[ "$(json_get "$work/half.report.json" 'sum("covers only part" in w for w in r["warnings"])')" = 1 ] || fail "half-covering size field: no warning in the report"
timeout 60 "$volmesh" mesh "$work/balls.nrrd" --size-field "$work/sf_same.nrrd" -o "$work/same.vtu" >/dev/null 2>"$work/same.err" || fail "size field on the image's grid: exit $?"
grep -q "covers only part" "$work/same.err" && fail "a size field on the image's own grid is warned about: $(cat "$work/same.err")"

# Row 25: a per-label size for a label that is not meshed.
refused label-size-absent 64 "^volmesh: error: --label-size 7=1: label 7 is not in the image .*balls.nrrd \(labels meshed: 1, 2\)" -- \
  "$volmesh" mesh "$work/balls.nrrd" --label-size 7=1 -o "$out"
refused label-size-unselected 64 "^volmesh: error: --label-size 2=1: label 2 is not among the selected labels \(1\)" -- \
  "$volmesh" mesh "$work/balls.nrrd" --labels 1 --label-size 2=1 -o "$out"
timeout 60 "$volmesh" mesh "$work/balls.nrrd" --label-size 2=1 -o "$work/label_size.vtu" --quiet || fail "--label-size for a label of the image: exit $?"

# Row 28: a binary tissues file: refused in one line that shows an escaped excerpt, never its raw bytes.
printf '1 liver\n2 bone\x1b]0;owned\x07\x00\x01\xff\n' >"$work/binary.txt"
refused tissues-binary 65 'binary.txt:2: not a text table of LABEL NAME lines: control byte 0x1b at column 7 \("2 bone\\x1b]0;owned\\x07\\x00\\x01\\xff"\)' -- \
  "$volmesh" mesh "$work/balls.nrrd" --tissues "$work/binary.txt" -o "$out"
head -c 3000 /dev/urandom | tr -d '\n' | sed 's/^/1 /' >"$work/random.txt"
printf '\0' >>"$work/random.txt"
refused tissues-random 65 "random.txt:1: not a text table" -- "$volmesh" mesh "$work/balls.nrrd" --tissues "$work/random.txt" -o "$out"

# Row 28: out of memory names the file. A label map of 1000^3 voxels (1 GB; gzip members of 16 MiB
# zeros, 1 MB on disk) under a 600 MB address space: the reader's allocation fails.
python3 - "$work/huge.nrrd" <<'PY'
import sys, zlib
voxels, block = 1000 ** 3, 1 << 24
def member(n):
    c = zlib.compressobj(9, zlib.DEFLATED, 31)
    return c.compress(bytes(n)) + c.flush()
full, rest = divmod(voxels, block)
with open(sys.argv[1], "wb") as f:
    f.write(b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 1000 1000 1000\nspacings: 1 1 1\nencoding: gzip\n\n")
    f.write(member(block) * full + member(rest))
PY
if (ulimit -v 600000 && "$volmesh" info "$work/balls.nrrd" >/dev/null 2>&1); then
  refused oom-info 75 "^volmesh: error: .*huge.nrrd: out of memory" -- bash -c 'ulimit -v 600000 && exec "$@"' - "$volmesh" info "$work/huge.nrrd"
  refused oom-mesh 75 "^volmesh: error: .*huge.nrrd: out of memory" -- bash -c 'ulimit -v 600000 && exec "$@"' - "$volmesh" mesh "$work/huge.nrrd" -o "$out"
  err=$(timeout 20 bash -c 'ulimit -v 600000 && exec "$@"' - "$slicer" --inputLabelMap "$work/huge.nrrd" "$out" 2>&1 >/dev/null); rc=$?
  [ $rc -eq 75 ] && grep -q "^VolmeshTetMesh: error: .*huge.nrrd: out of memory" <<<"$err" || fail "slicer out of memory: exit $rc: $err"
else
  echo "SKIP: out-of-memory checks: volmesh does not start in a 600 MB address space on this machine"
fi
finish
