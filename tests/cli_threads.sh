#!/usr/bin/env bash
# --threads: the same input and options give byte-identical mesh files and the same report (all but the
# times, the memory and the thread count itself) for 1, 2 and 4 threads, at order 1 and 2.
set -u
volmesh=$1
data=$2
python=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
source "$(dirname "$0")/cli_lib.sh"

for order in 1 2; do
  for threads in 1 2 4; do
    "$volmesh" mesh "$data/liver.inr.gz" --preset coarse --order "$order" --threads "$threads" --quiet \
      -o "$work/o$order-t$threads.msh" -o "$work/o$order-t$threads.vtu" --report "$work/o$order-t$threads.json" \
      || fail "order $order, $threads threads: exit $?"
  done
  for threads in 2 4; do
    for ext in msh vtu faces.vtu; do
      cmp -s "$work/o$order-t1.$ext" "$work/o$order-t$threads.$ext" || fail "order $order: .$ext differs between 1 and $threads threads"
    done
    "$python" - "$work/o$order-t1.json" "$work/o$order-t$threads.json" <<'PY' || fail "order $order: the reports differ between 1 and $threads threads"
import json, sys
one, other = (json.load(open(path)) for path in sys.argv[1:])
for r in (one, other):
    for key in ("seconds", "peak_rss_mib"):
        r.pop(key)
    r["parameters"].pop("threads")
    r["parameters"].pop("outputs")
    r.pop("input")
assert one == other, [k for k in one if one[k] != other.get(k)]
PY
  done
done
finish
