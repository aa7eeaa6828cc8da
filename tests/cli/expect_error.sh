#!/usr/bin/env bash
# expect_error.sh CODE PATTERN COMMAND...: passes when COMMAND exits with CODE and prints exactly
# one line on stderr, matching the extended regular expression PATTERN.
set -u
code=$1
pattern=$2
shift 2
err=$(mktemp)
trap 'rm -f "$err"' EXIT
"$@" >/dev/null 2>"$err"
rc=$?
lines=$(wc -l <"$err")
if [[ $rc -ne $code ]]; then
  echo "exit code $rc, expected $code; stderr:" && cat "$err"
  exit 1
fi
if [[ $lines -ne 1 ]]; then
  echo "stderr has $lines lines, expected 1:" && cat "$err"
  exit 1
fi
if ! grep -Eq -- "$pattern" "$err"; then
  echo "stderr does not match '$pattern':" && cat "$err"
  exit 1
fi
echo "ok: exit $rc, $(cat "$err")"
