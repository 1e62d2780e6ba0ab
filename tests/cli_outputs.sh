# volmesh mesh writes its outputs all or nothing (issue 15, row 16): an output or report that cannot be
# written is refused before any work, and one that fails while written (a full disk, here the file size
# limit) leaves none of the run's files, a file already at an output's path as it was, and no temporary.
volmesh=$1
work=$(mktemp -d)
trap 'chmod -R u+w "$work"; rm -rf "$work"' EXIT
source "$(dirname "$0")/cli_lib.sh"
make_labels "$work/balls.nrrd"
mkdir "$work/refused"

# A folder nobody may write into: root passes permission checks, so it gets sysfs, which takes no new file.
readonly_dir="$work/readonly"
mkdir "$readonly_dir" && chmod 555 "$readonly_dir"
if touch "$readonly_dir/probe" 2>/dev/null; then
  rm -f "$readonly_dir/probe"
  readonly_dir=/sys
fi

# Refused before any work: the input below is not an image at all, and it is never read (73, not 65).
printf 'not an image' >"$work/garbage.nrrd"
expect_refused second-output-unwritable 73 "$readonly_dir/a.msh: cannot write in folder" -- \
  mesh "$work/garbage.nrrd" -o "$work/refused/a.vtu" -o "$readonly_dir/a.msh"
expect_refused report-unwritable 73 "$readonly_dir/r.json: cannot write in folder" -- \
  mesh "$work/garbage.nrrd" -o "$work/refused/a.vtu" --report "$readonly_dir/r.json"
expect_refused report-folder-missing 73 "missing/r.json: cannot write, folder .*missing does not exist" -- \
  mesh "$work/garbage.nrrd" -o "$work/refused/a.vtu" --report "$work/refused/missing/r.json"
mkdir "$work/dir.vtu"
expect_refused second-output-is-folder 73 "dir.vtu: cannot write, it is a folder" -- \
  mesh "$work/garbage.nrrd" -o "$work/refused/a.vtu" -o "$work/dir.vtu"
expect_refused report-is-folder 73 "dir.vtu: cannot write, it is a folder" -- \
  mesh "$work/garbage.nrrd" -o "$work/refused/a.vtu" --report "$work/dir.vtu"
touch "$work/plain"
expect_refused folder-is-a-file 73 "folder .*plain is not a folder" -- mesh "$work/garbage.nrrd" -o "$work/plain/a.vtu"

# A write that fails half-way: under a 256 KiB file size limit the .vtu (about 200 KiB) is written, the
# .msh (about 400 KiB) is not. Before, a.vtu and a.faces.vtu stayed with exit 73.
mkdir "$work/full"
printf 'the previous run' >"$work/full/a.vtu"
check_full() {
  local name=$1 status=$2 err=$3
  [ "$status" -eq 73 ] || fail "$name: exit $status, expected 73 ($err)"
  grep -q "a.msh: write failed: File too large" <<<"$err" || fail "$name: message: $err"
  [ "$(cat "$work/full/a.vtu")" = "the previous run" ] || fail "$name: the earlier a.vtu was replaced"
  [ "$(ls -A "$work/full")" = "a.vtu" ] || fail "$name: left files: $(ls -A "$work/full")"
}
err=$(trap '' XFSZ; ulimit -f 256; "$volmesh" mesh "$work/balls.nrrd" -o "$work/full/a.vtu" -o "$work/full/a.msh" --quiet 2>&1)
check_full "file size limit" $? "$err"
# The same run without the limit writes both (the limit, not the run, made it fail).
"$volmesh" mesh "$work/balls.nrrd" -o "$work/full/b.vtu" -o "$work/full/b.msh" --quiet || fail "no limit: exit $?"
[ "$(stat -c %s "$work/full/b.vtu")" -lt 262144 ] && [ "$(stat -c %s "$work/full/b.msh")" -gt 262144 ] \
  || fail "sizes: b.vtu $(stat -c %s "$work/full/b.vtu"), b.msh $(stat -c %s "$work/full/b.msh") do not straddle the 256 KiB limit"
for f in b.vtu b.faces.vtu b.msh b.report.json; do [ -s "$work/full/$f" ] || fail "no limit: $f missing"; done
finish
