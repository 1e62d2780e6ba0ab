#!/usr/bin/env bash
# volmesh stats on meshes written by write_test_meshes and on broken meshes: figures, findings, exit statuses.
set -u
volmesh=$1
meshes=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

for file in box.vtu box.msh box_binary.msh box_22.msh box.mesh; do
  out=$("$volmesh" stats "$meshes/$file"); rc=$?
  [ $rc -eq 0 ] || fail "$file: exit $rc"
  grep -q "^tets: *768$" <<<"$out" || fail "$file: tet count: $out"
  grep -q "^valid: *yes" <<<"$out" || fail "$file: not valid: $out"
  grep -Eq "^ +3 +384 +1 +1 +2 " <<<"$out" || fail "$file: label 3 topology: $out"
  grep -Eq "^ +7 +384 +1 +1 +2 " <<<"$out" || fail "$file: label 7 topology: $out"
done

out=$("$volmesh" stats "$meshes/ball.msh" --json); rc=$?
[ $rc -eq 0 ] || fail "ball json: exit $rc"
python3 -c 'import json,sys; d=json.load(sys.stdin); assert d["tets"] > 0 and d["check"]["ok"], d' <<<"$out" || fail "ball json content"

"$volmesh" stats "$meshes/box.msh" --svg "$work/quality.svg" >/dev/null || fail "svg: exit $?"
head -c 200 "$work/quality.svg" | grep -Eq "<(\?xml|svg)" || fail "svg: not an SVG document"
tail -c 20 "$work/quality.svg" | grep -q "</svg>" || fail "svg: not closed"

# A mesh with one inverted tet: a finding in the report, exit 0, and exit 65 with --strict.
cat >"$work/inverted.mesh" <<'MESH'
MeshVersionFormatted 2
Dimension 3
Vertices
5
0 0 0 0
1 0 0 0
0 1 0 0
0 0 1 0
1 1 1 0
Tetrahedra
2
1 2 3 4 1
2 4 3 5 1
End
MESH
out=$("$volmesh" stats "$work/inverted.mesh"); rc=$?
[ $rc -eq 0 ] || fail "inverted: exit $rc"
grep -q "^finding: *1 inverted" <<<"$out" || fail "inverted: no finding: $out"
"$volmesh" stats "$work/inverted.mesh" --strict >/dev/null 2>"$work/err"; rc=$?
[ $rc -eq 65 ] || fail "inverted --strict: exit $rc"
grep -q "inverted.mesh: mesh has defects" "$work/err" || fail "inverted --strict message: $(cat "$work/err")"

# Truncated and unknown files: one line naming the file, exit 65; missing: 66.
head -c 2000 "$meshes/box.msh" >"$work/cut.msh"
err=$("$volmesh" stats "$work/cut.msh" 2>&1 >/dev/null); rc=$?
[ $rc -eq 65 ] || fail "truncated: exit $rc ($err)"
[ "$(wc -l <<<"$err")" -eq 1 ] && grep -q "cut.msh" <<<"$err" || fail "truncated: message: $err"
printf 'hello' >"$work/mesh.xyz"
"$volmesh" stats "$work/mesh.xyz" >/dev/null 2>&1; rc=$?
[ $rc -eq 65 ] || fail "unknown format: exit $rc"
"$volmesh" stats /nonexistent/mesh.vtu >/dev/null 2>&1; rc=$?
[ $rc -eq 66 ] || fail "missing: exit $rc"

if [ $failures -eq 0 ]; then echo "cli_stats: all checks passed"; else echo "cli_stats: $failures failures"; exit 1; fi
