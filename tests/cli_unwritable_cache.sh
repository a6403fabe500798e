#!/usr/bin/env bash
# An unwritable cache directory: one warning, and the command still works.
set -u
nvs=$1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
echo x > "$dir/file"
out=$(XDG_CACHE_HOME="$dir/file" "$nvs" selftest --size 64 2>&1)
rc=$?
printf '%s\n' "$out"
[ $rc = 0 ] || { echo "FAIL: exit code $rc"; exit 1; }
[ "$(printf '%s\n' "$out" | grep -c '^nvs: warning: pipeline cache directory .* is not writable')" = 1 ] || { echo "FAIL: expected one warning"; exit 1; }
