#!/usr/bin/env bash
# Damaged .vdb files and full disks, end to end (issue 15, rows 3, 4, 6 and the .vdb part of 26): each case
# exits with its status and one line naming the file, within bounded memory, and leaves no file behind.
set -u
volmesh=$1
data=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
source "$(dirname "$0")/cli_lib.sh"
mkdir -p "$work/refused" "$work/vdbtmp"
# OpenVDB's delayed loading copied every .vdb it opened to OPENVDB_TEMP_DIR (or TMPDIR) as
# openvdb_temp_XXXXXX; every run below must leave that folder empty.
export OPENVDB_TEMP_DIR="$work/vdbtmp" TMPDIR="$work/vdbtmp"

# peak_rss_mb -- COMMAND...: runs COMMAND (stdout and stderr to $work/out, $work/err), prints
# "STATUS PEAK_RSS_MB". `timeout` turns a hang into a failure (the cut file once ran for 87 s).
peak_rss_mb() {
  python3 - "$@" <<'PY'
import resource, subprocess, sys
with open(sys.argv[1], "w") as out, open(sys.argv[2], "w") as err:
    rc = subprocess.run(["timeout", "60"] + sys.argv[3:], stdout=out, stderr=err).returncode
print(rc, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss // 1024)
PY
}

# expect_damaged NAME FILE PATTERN: info and mesh each exit 65 with one line naming FILE and matching
# PATTERN, under 200 MB, and mesh leaves no output.
expect_damaged() {
  local name=$1 file=$2 pattern=$3 command rc rss
  for command in info mesh; do
    if [ $command = info ]; then
      read -r rc rss < <(peak_rss_mb "$work/out" "$work/err" "$volmesh" info "$file")
    else
      read -r rc rss < <(peak_rss_mb "$work/out" "$work/err" "$volmesh" mesh "$file" -o "$work/refused/x.vtu")
    fi
    [ "$rc" -eq 65 ] || fail "$name $command: exit $rc, expected 65: $(head -c 300 "$work/err")"
    [ "$(grep -c . "$work/err")" -eq 1 ] || fail "$name $command: not one line: $(head -c 300 "$work/err")"
    grep -Eq -- "^volmesh: error: $file: $pattern" "$work/err" || fail "$name $command: message lacks /$pattern/: $(head -c 300 "$work/err")"
    ! memory_bounds_apply || [ "$rss" -lt 200 ] || fail "$name $command: $rss MB"
    [ -z "$(ls -A "$work/refused")" ] || fail "$name $command: left $(ls -A "$work/refused")"
  done
}

"$volmesh" convert "$data/liver.inr.gz" "$work/l.vdb" || fail "convert liver to .vdb: exit $?"
size=$(stat -c %s "$work/l.vdb")

# Row 3: 500 bytes in the middle overwritten with 0xff crashed OpenVDB (SIGSEGV).
python3 - "$work/l.vdb" "$work/ff.vdb" <<'PY'
import sys
d = bytearray(open(sys.argv[1], "rb").read())
d[len(d) // 2:len(d) // 2 + 500] = b"\xff" * 500
open(sys.argv[2], "wb").write(d)
PY
expect_damaged "0xff in the middle" "$work/ff.vdb" "damaged OpenVDB file"

# Row 4: cut to 100,000 bytes it ran 87 s, reached 20 GB and printed a 4 GB line. Other lengths too.
for length in 100000 0 7 100 1000 $((size / 2)) $((size - 1)); do
  head -c "$length" "$work/l.vdb" >"$work/cut.vdb"
  expect_damaged "cut to $length bytes" "$work/cut.vdb" "(truncated|damaged OpenVDB file|empty file|not an OpenVDB file)"
done
printf 'grid: labels\nsize: 334 279 136\n' >"$work/text.vdb"
expect_damaged "text file" "$work/text.vdb" "not an OpenVDB file"

# A good .vdb still reads and meshes (a small one: the liver takes 15 s).
make_labels "$work/balls.nrrd"
"$volmesh" convert "$work/balls.nrrd" "$work/balls.vdb" || fail "convert balls to .vdb: exit $?"
out=$("$volmesh" info "$work/balls.vdb") || fail "info balls.vdb: exit $?"
grep -Eq "labels: +3" <<<"$out" || fail "info balls.vdb: $out"
"$volmesh" mesh "$work/balls.vdb" -o "$work/balls.vtu" >/dev/null 2>&1 || fail "mesh balls.vdb: exit $?"
[ -s "$work/balls.vtu" ] || fail "mesh balls.vdb: no mesh"
[ -z "$(ls -A "$work/vdbtmp")" ] || fail "OpenVDB temporaries left: $(ls -A "$work/vdbtmp")"

# Row 6: on a full disk, convert left a short file with exit 0. A file size limit (64 KB) makes writes
# fail as a full disk does (EFBIG; SIGXFSZ ignored instead of killing volmesh).
mkdir -p "$work/full"
for ext in vdb nii nii.gz mha nrrd inr inr.gz; do
  out_file="$work/full/x.$ext"
  err=$( (trap '' XFSZ; ulimit -f 64; "$volmesh" convert "$data/skull_2.9.inr" "$out_file") 2>&1 >/dev/null); rc=$?
  [ $rc -eq 73 ] || fail "full disk .$ext: exit $rc, expected 73 ($err)"
  [ "$(grep -c . <<<"$err")" -eq 1 ] || fail "full disk .$ext: not one line: $err"
  grep -q "^volmesh: error: $out_file: " <<<"$err" || fail "full disk .$ext: message does not name the output: $err"
  [ -z "$(ls -A "$work/full")" ] || fail "full disk .$ext: left $(ls -A "$work/full")"
  "$volmesh" convert "$data/skull_2.9.inr" "$out_file" || fail "convert to .$ext without a limit: exit $?"
  rm -f "$out_file"
done
[ -z "$(ls -A "$work/vdbtmp")" ] || fail "OpenVDB temporaries left: $(ls -A "$work/vdbtmp")"

finish
