# Shared helpers for the end-to-end tests (sourced). Counts checks and prints
# "N passed, N failed" at the end.
passed=0; failed=0
ok()   { passed=$((passed + 1)); }
bad()  { failed=$((failed + 1)); echo "FAIL: $*" >&2; }
check() { local what=$1; shift; if "$@"; then ok; else bad "$what"; fi; }
finish() { echo "$passed passed, $failed failed"; [ "$failed" -eq 0 ]; }
# expect_fail WHAT PATTERN -- command...: the command must exit non-zero and its
# first stderr line must contain PATTERN.
expect_fail() {
  local what=$1 pattern=$2; shift 3
  local err; err=$(mktemp)
  if "$@" 2>"$err" >/dev/null; then bad "$what: exited 0"; rm -f "$err"; return; fi
  local first; first=$(head -n 1 "$err")
  if grep -qF -- "$pattern" <<<"$first"; then ok; else bad "$what: first line '$first' lacks '$pattern'"; fi
  rm -f "$err"
}
