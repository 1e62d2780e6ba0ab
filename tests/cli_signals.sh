# Signals while volmesh mesh writes (issue 15, rows 15 and 26): SIGINT, SIGTERM and SIGHUP once the
# outputs are being written give exit 130 and leave no output, no report and no temporary. Before, the run
# went on to exit 0 with every output (SIGINT, SIGTERM), or died leaving its .tmp- files (SIGHUP).
# The signal is sent when the first output's temporary appears, so it lands while the writing is under way
# whatever the machine's speed; a run that finished before it was seen is retried, then reported.
volmesh=$1
data=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
source "$(dirname "$0")/cli_lib.sh"

# signal_while_writing SIG: one run, signalled when its first temporary (.tmp-<pid>-<n>-a.msh) is there.
# Prints the exit status; "missed" if the run ended before the temporary was seen.
signal_while_writing() {
  local sig=$1 dir="$work/$1"
  rm -rf "$dir" && mkdir "$dir"
  # Several outputs, the ASCII .msh first: writing them takes a good part of a second.
  "$volmesh" mesh "$data/skull_2.9.inr" --iso 2.9 -o "$dir/a.msh" -o "$dir/a.vtu" -o "$dir/b.msh" -o "$dir/a.mesh" -o "$dir/a.inp" \
    --quiet 2>"$work/$sig.err" &
  local pid=$!
  until compgen -G "$dir/.tmp-*-a.msh" >/dev/null; do
    if ! kill -0 $pid 2>/dev/null; then
      wait $pid
      echo missed
      return
    fi
    sleep 0.01
  done
  kill -"$sig" $pid
  wait $pid
  echo $?
}

for sig in INT TERM HUP; do
  rc=missed
  for attempt in 1 2 3; do
    rc=$(signal_while_writing $sig)
    [ "$rc" != missed ] && break
  done
  if [ "$rc" = missed ]; then
    fail "SIG$sig: the run finished three times before its first temporary was seen (too fast to test)"
    continue
  fi
  [ "$rc" -eq 130 ] || fail "SIG$sig while writing: exit $rc, expected 130: $(tail -1 "$work/$sig.err")"
  [ -z "$(ls -A "$work/$sig")" ] || fail "SIG$sig while writing: left files: $(ls -A "$work/$sig")"
  grep -q "cancelled during write" "$work/$sig.err" || fail "SIG$sig while writing: message: $(tail -1 "$work/$sig.err")"
done

# SIGHUP (a closed terminal) during refinement: as SIGINT and SIGTERM, exit 130 and nothing left; by
# default it killed the process at once.
mkdir "$work/hup-refine"
# The skull at 2 mm: reading and the oracle take 0.02 s, refinement 4 s or more on 2 cores.
"$volmesh" mesh "$data/skull_2.9.inr" --iso 2.9 --facet-size 2 --facet-distance 0.5 --cell-size 2 --radius-edge 2 \
  -o "$work/hup-refine/s.vtu" 2>"$work/hup-refine.err" &
pid=$!
sleep 1.5  # mid-refinement
kill -0 $pid 2>/dev/null || fail "SIGHUP: the run ended before the signal (too fast to test)"
kill -HUP $pid
wait $pid; rc=$?
[ $rc -eq 130 ] || fail "SIGHUP during refinement: exit $rc, expected 130: $(tail -1 "$work/hup-refine.err")"
[ -z "$(ls -A "$work/hup-refine")" ] || fail "SIGHUP during refinement: left files: $(ls -A "$work/hup-refine")"
finish
