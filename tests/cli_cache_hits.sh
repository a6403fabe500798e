#!/usr/bin/env bash
# A second start of nvs finds every pipeline in the persistent cache (NVS_PROFILE=1 says so).
set -u
nvs=$1
export XDG_CACHE_HOME=$(mktemp -d)
trap 'rm -rf "$XDG_CACHE_HOME"' EXIT
first=$(NVS_PROFILE=1 "$nvs" selftest --size 128 2>&1) || { printf '%s\n' "$first"; exit 1; }
second=$(NVS_PROFILE=1 "$nvs" selftest --size 128 2>&1) || { printf '%s\n' "$second"; exit 1; }
printf '%s\n' "$second"
line1=$(printf '%s\n' "$first" | grep '^pipeline cache:')
line2=$(printf '%s\n' "$second" | grep '^pipeline cache:')
echo "first start:  $line1"
echo "second start: $line2"
[[ $line1 =~ \(0\ from\ the\ cache\ file ]] || { echo "FAIL: the first start should compile everything"; exit 1; }
[[ $line2 =~ ,\ 0\ misses ]] || { echo "FAIL: the second start compiled a pipeline"; exit 1; }
printf '%s\n' "$second" | grep -q '^gemm_texel\|^gemm_tiled' || { echo "FAIL: no per-kernel profile table"; exit 1; }
