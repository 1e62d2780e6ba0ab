#!/usr/bin/env bash
# volmesh info on damaged image files (issue 15, rows 5, 13, 19, 20): each is refused with its exit status and
# exactly one line on stderr that names the file (no library output), within a 500 MB address space (a reader
# that allocates what a lying header claims dies of "out of memory" instead, exit 75). The same layouts
# with their data intact read.
set -u
volmesh=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
source "$(dirname "$0")/cli_lib.sh"
cd "$work" || exit 1

python3 - <<'PY'
import gzip, math, struct, zlib

n = 10  # a 10^3 ball of label 1 (552 voxels): the intact images
ball = bytes(1 if math.dist((i, j, k), (4.5, 4.5, 4.5)) < 5 else 0 for k in range(n) for j in range(n) for i in range(n))
def write(name, data):
    open(name, "wb").write(data.encode() if isinstance(data, str) else data)

# Row 13: headers claiming 2000^3 uint8 voxels (8 GB) over 8 KB of data.
data = bytes([1]) * 8192
nrrd = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2000 2000 2000\n"
write("claim_raw.nrrd", nrrd.encode() + b"encoding: raw\n\n" + data)
write("claim_gzip.nrrd", nrrd.encode() + b"encoding: gzip\n\n" + gzip.compress(data))
write("claim_text.nrrd", nrrd + "encoding: ascii\n\n" + "1 " * 4096)
write("claim_bzip2.nrrd", nrrd.encode() + b"encoding: bzip2\n\n" + data)
write("claim_detached.nhdr", nrrd + "encoding: raw\ndata file: claim.raw\n\n")
write("claim.raw", data)
inr = "#INRIMAGE-4#{\nXDIM=2000\nYDIM=2000\nZDIM=2000\nVDIM=1\nTYPE=unsigned fixed\nPIXSIZE=8 bits\nCPU=decm\nVX=1\nVY=1\nVZ=1\n"
inr = (inr + "\n" * (252 - len(inr)) + "##}\n").encode()
write("claim.inr", inr + data)
write("claim.inr.gz", gzip.compress(inr + data))

# Row 5: a MetaImage zlib stream cut at 2/3, CompressedDataSize adjusted to the cut ("honest") or not.
mha = f"ObjectType = Image\nNDims = 3\nDimSize = {n} {n} {n}\nElementType = MET_UCHAR\n"
stream = zlib.compress(ball)
cut = stream[: len(stream) * 2 // 3]
write("ball.mha", mha.encode() + f"CompressedData = True\nCompressedDataSize = {len(stream)}\nElementDataFile = LOCAL\n".encode() + stream)
write("cut_honest.mha", mha.encode() + f"CompressedData = True\nCompressedDataSize = {len(cut)}\nElementDataFile = LOCAL\n".encode() + cut)
write("cut_size_kept.mha", mha.encode() + f"CompressedData = True\nCompressedDataSize = {len(stream)}\nElementDataFile = LOCAL\n".encode() + cut)
hdr = bytearray(352)
struct.pack_into("<i", hdr, 0, 348)
struct.pack_into("<8h", hdr, 40, 3, n, n, n, 1, 1, 1, 1)
struct.pack_into("<hh", hdr, 70, 2, 8)
struct.pack_into("<8f", hdr, 76, 1, 1, 1, 1, 1, 1, 1, 1)
struct.pack_into("<f", hdr, 108, 352)
hdr[344:348] = b"n+1\0"
nii = gzip.compress(bytes(hdr) + ball)
write("ball.nii.gz", nii)
write("cut.nii.gz", nii[: len(nii) * 2 // 3])
write("checksum_cut.nii.gz", nii[:-8])
gz = gzip.compress(ball)
write("cut_gzip.nrrd", f"NRRD0004\ntype: uint8\ndimension: 3\nsizes: {n} {n} {n}\nencoding: gzip\n\n".encode() + gz[: len(gz) * 2 // 3])
small_inr = f"#INRIMAGE-4#{{\nXDIM={n}\nYDIM={n}\nZDIM={n}\nVDIM=1\nTYPE=unsigned fixed\nPIXSIZE=8 bits\nCPU=decm\nVX=1\nVY=1\nVZ=1\n"
small_inr = (small_inr + "\n" * (252 - len(small_inr)) + "##}\n").encode()
write("checksum_cut.inr.gz", gzip.compress(small_inr + ball)[:-8])

# Row 20: data files the header names, missing; and the same headers with their files there.
write("list_missing.mha", mha + "ElementDataFile = LIST\n" + "".join(f"gone{k}.raw\n" for k in range(n)))
write("pattern_missing.mha", mha + "ElementDataFile = gone%03d.raw 1 10 1\n")
write("raw_missing.mhd", mha + "ElementDataFile = gone.raw\n")
write("data_file_missing.nhdr", f"NRRD0004\ntype: uint8\ndimension: 3\nsizes: {n} {n} {n}\nencoding: raw\ndata file: gone.raw\n\n")
for k in range(n):
    write(f"slice{k + 1:03d}.raw", ball[k * n * n : (k + 1) * n * n])
write("list.mha", mha + "ElementDataFile = LIST\n" + "".join(f"slice{k + 1:03d}.raw\n" for k in range(n)))
write("pattern.mha", mha + "ElementDataFile = slice%03d.raw 1 10 1\n")
write("ball.raw", ball)
write("ball.mhd", mha + "ElementDataFile = ball.raw\n")
write("ball.nhdr", f"NRRD0004\ntype: uint8\ndimension: 3\nsizes: {n} {n} {n}\nencoding: raw\ndata file: ball.raw\n\n")

# Row 19: headers MetaIO and niftilib print about.
write("dimsize.mha", "ObjectType = Image\nNDims = 3\nDimSize = 10 x 10\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n".encode() + ball)
write("nan.mha", mha.replace("ElementType", "ElementSpacing = nan nan 1\nOffset = nan 0 0\nElementType").encode() + b"ElementDataFile = LOCAL\n" + ball)
bad = bytearray(hdr)
bad[344:348] = b"xyz\0"
write("magic.nii", bytes(bad) + ball)
write("magic.nii.gz", gzip.compress(bytes(bad) + ball))
bad = bytearray(hdr)
struct.pack_into("<h", bad, 40, 9)
write("dim0.nii", bytes(bad) + ball)
PY

# refused NAME STATUS PATTERN: `volmesh info NAME` in 500 MB exits STATUS with exactly one stderr line,
# "volmesh: error: NAME: ..." matching PATTERN.
refused() {
  local name=$1 status=$2 pattern=$3 err rc
  err=$( (! memory_bounds_apply || ulimit -v 500000; "$volmesh" info "$name" 2>&1 >/dev/null) ); rc=$?
  [ $rc -eq "$status" ] || fail "$name: exit $rc, expected $status ($err)"
  [ "$(printf '%s\n' "$err" | wc -l)" -eq 1 ] || fail "$name: stderr is not one line: $err"
  grep -Eq -- "^volmesh: error: $name: .*$pattern" <<<"$err" || fail "$name: message lacks the file or /$pattern/: $err"
}

# read NAME: `volmesh info NAME` exits 0 with nothing on stderr and finds the ball's 552 voxels.
read_ok() {
  local name=$1 out err rc
  out=$("$volmesh" info "$1" 2>"$work/stderr"); rc=$?
  err=$(cat "$work/stderr")
  [ $rc -eq 0 ] || fail "$name: exit $rc ($err)"
  [ -z "$err" ] || fail "$name: stderr: $err"
  grep -Eq "^ +1 +552 +1$" <<<"$out" || fail "$name: not the ball's 552 voxels: $out"
}

for f in claim_raw.nrrd claim_text.nrrd claim_detached.nhdr claim.inr claim.inr.gz claim_gzip.nrrd; do
  refused "$f" 65 "truncated file: the header announces 8000000000 bytes of voxels"
done
refused claim_bzip2.nrrd 65 "bzip2"

refused cut_honest.mha 65 "compressed data ends early"
refused cut_size_kept.mha 65 "truncated file"
refused cut.nii.gz 65 "truncated file"
refused checksum_cut.nii.gz 65 "compressed data ends early"
refused checksum_cut.inr.gz 65 "compressed data ends early"
refused cut_gzip.nrrd 65 "cannot read voxels"

refused list_missing.mha 66 "data file gone0\.raw is missing"
refused pattern_missing.mha 66 "data file gone001\.raw is missing"
refused raw_missing.mhd 66 "data file gone\.raw is missing"
refused data_file_missing.nhdr 66 "data file gone\.raw is missing"

refused dimsize.mha 65 "DimSize.*x is not a size"
refused nan.mha 65 "ElementSpacing.*nan is not a finite number"
refused magic.nii 65 "no NIfTI-1 magic"
refused magic.nii.gz 65 "no NIfTI-1 magic"
refused dim0.nii 65 "9 dimensions"

for f in ball.mha ball.nii.gz list.mha pattern.mha ball.mhd ball.nhdr; do read_ok "$f"; done

finish
