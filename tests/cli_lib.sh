# Shared by the end-to-end shell tests: a failure counter and small synthetic images.
# Source it after setting `work` (a scratch folder the test removes).
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
finish() {
  [ "$failures" -eq 0 ] && echo "all checks passed" && exit 0
  echo "$failures check(s) failed"
  exit 1
}

# make_labels FILE [RADIUS_MM]: a 24^3 label map (1 mm voxels, rotated and offset LPS frame): label 1 a ball
# of RADIUS_MM (default 8), label 2 a ball of radius 3.5 inside it. Meshes in about a second.
make_labels() {
  python3 - "$1" "${2:-8}" <<'PY'
import math, struct, sys
n, r = 24, float(sys.argv[2])
data = bytearray()
for k in range(n):
    for j in range(n):
        for i in range(n):
            d = math.dist((i, j, k), (11.5, 11.5, 11.5))
            data.append(2 if d < 3.5 else 1 if d < r else 0)
with open(sys.argv[1], "wb") as f:
    f.write(b"NRRD0004\ntype: uint8\ndimension: 3\nspace: left-posterior-superior\nsizes: 24 24 24\n"
            b"space directions: (0.8,0.6,0) (-0.6,0.8,0) (0,0,1)\nspace origin: (10,-20,30)\nencoding: raw\n\n")
    f.write(bytes(data))
PY
}

# json_get FILE EXPR: evaluates a Python expression on the parsed JSON `r` and prints it.
json_get() { python3 -c "import json,sys; r=json.load(open(sys.argv[1])); print($2)" "$1"; }

# expect_refused NAME STATUS PATTERN -- ARGS...: `$volmesh ARGS` exits STATUS with one line on stderr
# matching PATTERN and leaves nothing in $work/refused (which the caller creates).
expect_refused() {
  local name=$1 status=$2 pattern=$3
  shift 4
  local err rc
  err=$("$volmesh" "$@" 2>&1 >/dev/null); rc=$?
  [ $rc -eq "$status" ] || fail "$name: exit $rc, expected $status ($err)"
  grep -Eq -- "$pattern" <<<"$err" || fail "$name: message lacks /$pattern/: $err"
  [ "$(grep -c . <<<"$err")" -le 1 ] || fail "$name: more than one line: $err"
  [ -z "$(ls -A "$work/refused" 2>/dev/null)" ] || fail "$name: left files: $(ls -A "$work/refused")"
}

# The sanitizer build's tests run with VOLMESH_TEST_SANITIZED set (top CMakeLists.txt): AddressSanitizer
# reserves terabytes of address space and keeps freed memory in quarantine, so address-space caps
# (ulimit -v) and peak-memory bounds measure it, not volmesh; they are checked only without it.
memory_bounds_apply() { [ -z "${VOLMESH_TEST_SANITIZED:-}" ]; }
