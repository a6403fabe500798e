#!/usr/bin/env bash
# Synchronization validation (NVS_VALIDATION=sync: the Khronos layer's hazard checks on top of
# the usual ones) over a data-generation run and training steps with validation and a
# checkpoint: no message. The rest of the suite runs with the plain layer, which does not look
# for missing barriers.
set -euo pipefail
source "$(dirname "$0")/cli_lib.sh"
export NVS_VALIDATION=sync
run "$d/log" data make --out "$d/data" --categories chair,car --per-category 3 --size 32
run "$d/log" train --data "$d/data" --preset "$tiny" --out "$d/run" --epochs 1
grep -q "^trained after [0-9]* steps (1 epochs done)" "$d/log" || { cat "$d/log"; fail "training did not finish its epoch"; }
echo "OK"
