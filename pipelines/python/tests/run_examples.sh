#!/usr/bin/env bash
# The Python examples run as a user runs them: the NIfTI one on the bundled liver (converted to .nii.gz by
# volmesh convert), its .msh checked by volmesh stats; the numpy one writes a PNG histogram.
# Usage: run_examples.sh VOLMESH PYTHON TESTDATA EXAMPLES  (PYTHONPATH holds the built module)
set -u
volmesh=$1 python=$2 data=$3 examples=$4
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

"$volmesh" convert "$data/liver.inr.gz" "$work/liver.nii.gz" || fail "convert the liver to NIfTI"
out=$("$python" "$examples/mesh_nifti.py" "$work/liver.nii.gz" "$work/liver.msh" --preset coarse) || fail "mesh_nifti.py: exit $?"
echo "$out"
grep -q "^valid: yes" <<<"$out" || fail "mesh_nifti.py: the mesh is not valid"
"$volmesh" stats "$work/liver.msh" | grep -q "^valid: *yes" || fail "volmesh stats: liver.msh not valid"

out=$("$python" "$examples/quality_histogram.py" "$work/quality.png") || fail "quality_histogram.py: exit $?"
echo "$out"
[ "$(head -c 8 "$work/quality.png" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ] || fail "quality.png is not a PNG"
echo "examples: ok"
