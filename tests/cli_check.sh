#!/usr/bin/env bash
# cli_check.sh RC REGEX CMD...: runs CMD, passes when it exits with RC and its output (stdout
# and stderr together) has a line matching the extended REGEX, and no validation message.
set -u
want_rc=$1 regex=$2
shift 2
out=$("$@" 2>&1)
rc=$?
printf '%s\n' "$out"
if [ "$rc" != "$want_rc" ]; then echo "FAIL: exit code $rc, expected $want_rc"; exit 1; fi
if ! printf '%s\n' "$out" | grep -Eq -- "$regex"; then echo "FAIL: no line matches: $regex"; exit 1; fi
if printf '%s\n' "$out" | grep -q '\[vulkan validation\]'; then echo "FAIL: validation message"; exit 1; fi
exit 0
