#!/usr/bin/env bash
# volmesh info on the bundled images and on bad input: the facts printed and the exit statuses.
set -u
volmesh=$1
data=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0

fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

# expect_output NAME PATTERN: the last command's stdout ($out) contains PATTERN (extended regex)
expect_output() { grep -Eq -- "$2" <<<"$out" || fail "$1: output lacks /$2/"; }

out=$("$volmesh" info "$data/skull_2.9.inr" --iso 2.9); rc=$?
[ $rc -eq 0 ] || fail "skull: exit $rc"
expect_output skull "size: +64 x 64 x 64 voxels"
expect_output skull "spacing: +3\.943050 3\.943050 3\.650790 mm"
expect_output skull "pixel type: float32 \(grey level\)"
expect_output skull "isovalue: +2\.9, [0-9]+ voxels above"

out=$("$volmesh" info "$data/liver.inr.gz"); rc=$?
[ $rc -eq 0 ] || fail "liver: exit $rc"
expect_output liver "size: +438 x 353 x 165 voxels"
expect_output liver "pixel type: uint8 \(label map\)"
expect_output liver "labels: +5"
for label in 84 85 127 255; do
  expect_output liver "^ +$label +[0-9]+ +[1-9][0-9]*$"
done

out=$("$volmesh" info "$data/liver.inr.gz" --json); rc=$?
[ $rc -eq 0 ] || fail "liver json: exit $rc"
python3 -c 'import json,sys; d=json.load(sys.stdin); assert [l["label"] for l in d["labels"]]==[0,84,85,127,255], d' <<<"$out" \
  || fail "liver json: labels"

# expect_error NAME STATUS PATTERN -- ARGS...: exit STATUS, one stderr line naming the problem, no stdout.
expect_error() {
  local name=$1 status=$2 pattern=$3
  shift 4
  local err rc
  err=$("$volmesh" "$@" 2>&1 >"$work/stdout"); rc=$?
  [ $rc -eq "$status" ] || fail "$name: exit $rc, expected $status ($err)"
  [ "$(wc -l <<<"$err")" -eq 1 ] || fail "$name: error is not one line: $err"
  grep -Eq -- "$pattern" <<<"$err" || fail "$name: error lacks /$pattern/: $err"
  [ -s "$work/stdout" ] && fail "$name: printed to stdout"
  return 0
}

expect_error missing 66 "/nonexistent/ct\.nrrd: no such file" -- info /nonexistent/ct.nrrd
printf 'hello' >"$work/scan.xyz"
expect_error extension 65 "scan\.xyz: unknown image format" -- info "$work/scan.xyz"
head -c 100000 "$data/skull_2.9.inr" >"$work/cut.inr"
expect_error truncated 65 "cut\.inr: truncated file" -- info "$work/cut.inr"
expect_error iso 64 "skull_2\.9\.inr: isovalue 5000 is outside" -- info "$data/skull_2.9.inr" --iso 5000
expect_error usage 64 "" -- info
expect_error labels-of-float 64 "cannot be read as a label map" -- info "$data/skull_2.9.inr" --as labels

"$volmesh" --version | grep -Eq '^volmesh [0-9]+\.[0-9]+\.[0-9]+$' || fail "--version"
"$volmesh" --help | grep -q "Exit status" || fail "--help lacks exit statuses"

if [ $failures -eq 0 ]; then echo "cli_info: all checks passed"; else echo "cli_info: $failures failures"; exit 1; fi
