#!/usr/bin/env bash
# `nvs train` as a user runs it, on a tiny generated dataset and a tiny config of the small
# preset's structure: the run directory, a resumed run equal to an uninterrupted one (the same
# checkpoint bytes, the same metrics lines), Ctrl-C, a warm start from a pix2vox run, and the
# refusals: a run directory already holding a run, or
# in use by another process, changed settings on resume, a truncated checkpoint, another model's checkpoint,
# missing views, a non-finite loss.
set -euo pipefail
source "$(dirname "$0")/cli_lib.sh"
steps() { grep -o '"step":[0-9]*,"epoch":[0-9]*,"loss":[^,]*' "$1"; }

run "$d/log" data make --out "$d/data" --categories chair,table,car,airplane --per-category 4 --size 32
args=(--data "$d/data" --preset "$tiny")

# Uninterrupted: two epochs, a metrics line per step and per epoch, both checkpoints.
run "$d/log" train "${args[@]}" --out "$d/a"
cat "$d/log"
grep -q "^trained after [0-9]* steps (2 epochs done)" "$d/log" || fail "summary line"
for f in config.json metrics.jsonl last.safetensors best.safetensors; do [ -s "$d/a/$f" ] || fail "$f missing"; done
[ "$(grep -c '"val_iou"' "$d/a/metrics.jsonl")" = 2 ] || { cat "$d/a/metrics.jsonl"; fail "no val_iou on each epoch's line"; }
n=$(steps "$d/a/metrics.jsonl" | wc -l)
[ "$n" -ge 6 ] || fail "$n step lines"
grep -q '"image_size": 28' "$d/a/config.json" || fail "config.json is not the resolved config"

# Stopped after 3 steps, then resumed: the same metrics and the same final checkpoint, byte for byte.
run "$d/log" train "${args[@]}" --out "$d/b" --max-steps 3
grep -q "^stopped after 3 steps" "$d/log" || { cat "$d/log"; fail "max-steps summary"; }
run "$d/log" train "${args[@]}" --out "$d/b" --resume
diff <(steps "$d/a/metrics.jsonl") <(steps "$d/b/metrics.jsonl") || fail "resumed losses differ from the uninterrupted run's"
[ "$(grep -c . "$d/b/metrics.jsonl")" = "$(grep -c . "$d/a/metrics.jsonl")" ] || fail "metrics lines missing or repeated"
cmp "$d/a/last.safetensors" "$d/b/last.safetensors" || fail "resumed final checkpoint differs"

# Ctrl-C: the step in flight finishes, last.safetensors is written, exit 130; --resume
# completes (the run asked for 50 epochs, so it is still going when the signal comes; the
# resumed one for the 2 of the run above).
"$nvs" train "${args[@]}" --out "$d/c" --checkpoint-every 0 --epochs 50 >"$d/log" 2>&1 &
pid=$!
for _ in $(seq 600); do [ -s "$d/c/metrics.jsonl" ] && break; sleep 0.1; done
kill -INT $pid
status=0; wait $pid || status=$?
[ "$status" = 130 ] || { cat "$d/log"; fail "Ctrl-C exit status $status"; }
grep -q "^continue with: nvs train" "$d/log" || { cat "$d/log"; fail "Ctrl-C message"; }
run "$d/log" train "${args[@]}" --out "$d/c" --resume --epochs 2
cmp "$d/a/last.safetensors" "$d/c/last.safetensors" || fail "run resumed after Ctrl-C differs"

# Refusals, each one line naming the file or the setting, none touching the run.
refused ".*/a: already holds a run \(last.safetensors\); pass --resume" train "${args[@]}" --out "$d/a"
refused ".*/a/last.safetensors: --batch 4 differs from the run's 2" train "${args[@]}" --out "$d/a" --resume --batch 4
refused ".*/a/last.safetensors: --preset small differs" train --data "$d/data" --preset small --out "$d/a" --resume
cmp "$d/a/last.safetensors" "$d/b/last.safetensors" || fail "a refused run changed the checkpoint"
refused ".*/none/last.safetensors: nothing to resume" train "${args[@]}" --out "$d/none" --resume
mkdir "$d/t" && head -c 1000 "$d/a/last.safetensors" >"$d/t/last.safetensors"
refused ".*/t/last.safetensors: " train "${args[@]}" --out "$d/t" --resume

# A learning rate that sends the weights to infinity: the run stops at once, naming the step and
# the tensor, and writes no checkpoint of that state.
refused "step 1: .*non-finite.*; stopped; no checkpoint was written" train "${args[@]}" --out "$d/n" --lr 1e38 --checkpoint-every 1
[ ! -e "$d/n/last.safetensors" ] || fail "a non-finite state was saved"

# Warm start: the reconstructor from a pix2vox run, NVS-Net from its initialisation. At a
# learning rate too small to move a weight, a step later the run's tensors are still those.
sed 's/"base": "small",/"base": "small", "mode": "pix2vox",/' "$tiny" >"$d/pix2vox.json"
run "$d/log" train --data "$d/data" --preset "$d/pix2vox.json" --out "$d/p" --epochs 1
run "$d/log" train "${args[@]}" --out "$d/w" --warm-start "$d/p/last.safetensors" --lr 1e-30 --max-steps 1
grep -q "warm start: [0-9]* reconstructor tensors from .*/p/last.safetensors" "$d/log" || { cat "$d/log"; fail "warm start line"; }
run "$d/log" train "${args[@]}" --out "$d/f" --lr 1e-30 --max-steps 1
for t in encoder.vgg.0.weight decoder.layer1.0.weight merger.layer1.0.weight refiner.layer1.0.weight; do
  [ "$(tensor "$d/w/last.safetensors" $t)" = "$(tensor "$d/p/last.safetensors" $t)" ] || fail "warm start: $t is not the pix2vox run's"
done
[ "$(tensor "$d/w/last.safetensors" nvs_net.layer1.0.weight)" = "$(tensor "$d/f/last.safetensors" nvs_net.layer1.0.weight)" ] ||
  fail "warm start: NVS-Net is not the fresh initialisation"
sed 's/"fusion": {"channels": \[4, 1\]}/"fusion": {"channels": [2, 1]}/' "$tiny" >"$d/other.json"
refused ".*/p/last.safetensors: made for another model: 'fusion.channels" train --data "$d/data" --preset "$d/other.json" --out "$d/o" --warm-start "$d/p/last.safetensors"
refused "--warm-start .*: a resumed run keeps the weights" train "${args[@]}" --out "$d/w" --resume --warm-start "$d/p/last.safetensors"

# Two runs into one directory at once: the second is refused while the first holds it, with or
# without --resume (whichever it would need by then), and the first finishes untouched.
"$nvs" train "${args[@]}" --out "$d/busy" --epochs 20 >"$d/busy.log" 2>&1 &
busy=$!
while [ ! -e "$d/busy/config.json" ] && kill -0 $busy 2>/dev/null; do sleep 0.05; done
resume=(); [ -e "$d/busy/last.safetensors" ] && resume=(--resume)
refused ".*/busy: in use by another nvs train" train "${args[@]}" --out "$d/busy" "${resume[@]}"
kill -INT $busy
status=0; wait $busy || status=$?
[ "$status" = 130 ] || { cat "$d/busy.log"; fail "the first run did not stop cleanly on Ctrl-C ($status)"; }
run "$d/log" train "${args[@]}" --out "$d/busy" --resume --max-steps 1 --epochs 20

# Missing views: a view's image removed is an error naming it.
victim=$(ls -d "$d"/data/chair/* | head -1)
rm "$victim/01.png"
refused ".*01.png" train "${args[@]}" --out "$d/m"
echo "OK"
