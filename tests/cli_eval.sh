#!/usr/bin/env bash
# `nvs eval` as a user runs it: a tiny 3d-nvs run and a tiny pix2vox run on a tiny generated
# dataset, evaluated on the test split (the threshold chosen on the validation split): the
# report, its figures, the JSON with every number of the table; and the refusals: no model, a
# model of the wrong mode on either side, models of different view sets, an empty split, a
# threshold outside the protocol's.
set -euo pipefail
source "$(dirname "$0")/cli_lib.sh"

run "$d/log" data make --out "$d/data" --categories chair,table,car,airplane --per-category 6 --size 32
sed 's/"base": "small",/"base": "small", "mode": "pix2vox",/' "$tiny" >"$d/pix2vox.json"
run "$d/log" train --data "$d/data" --preset "$tiny" --out "$d/nvs" --epochs 1
run "$d/log" train --data "$d/data" --preset "$d/pix2vox.json" --out "$d/p2v" --epochs 1

run "$d/log" eval --run "$d/nvs" --pix2vox "$d/p2v" --data "$d/data" --bases 2 --samples 2
cat "$d/log"
r="$d/nvs/eval"
for f in report.md eval.json rank_curve.png view_choice.png samples.png; do [ -s "$r/$f" ] || fail "$f missing"; done
grep -q "^| \*\*overall\*\* |" "$r/report.md" || fail "no overall row in the table"
grep -q "^| category | objects | 3d-nvs | pix2vox-fixed | random | farthest | single-view | oracle |" "$r/report.md" || fail "table header"
grep -Eq "^- (holds|does not hold): 3D-NVS above random" "$r/report.md" || fail "claims"
grep -q "best for 3d-nvs on the [0-9]* validation objects" "$r/report.md" || fail "threshold not chosen on the validation split"
grep -q "^| \*\*overall\*\* |" "$d/log" || fail "the table is not printed"
for key in '"split": "test"' '"threshold"' '"rank_curve"' '"selection_accuracy"' '"regret"' '"view_choice"' '"ci95"' \
  '"iou_by_threshold"' '"pix2vox-fixed"' '"rank-3"' '"oracle"'; do
  grep -q "$key" "$r/eval.json" || fail "eval.json lacks $key"
done
# The table's overall row counts the objects the JSON counts.
objects=$(grep -o '"objects": [0-9]*' "$r/eval.json" | head -1 | grep -o '[0-9]*$')
grep -q "^| \*\*overall\*\* | $objects |" "$r/report.md" || fail "the table's object count is not the JSON's ($objects)"

# --checkpoint and --json; a fixed threshold.
run "$d/log" eval --checkpoint "$d/nvs/last.safetensors" --data "$d/data" --bases 1 --out "$d/e2" --json "$d/e2.json" --threshold 0.5
grep -q '"threshold": 0.5' "$d/e2.json" || fail "--threshold 0.5 not reported"
grep -q "given by --threshold" "$d/e2/report.md" || fail "threshold source"

refused "eval: give the model as one of --run RUN or --checkpoint CKPT" eval --data "$d/data"
refused ".*/p2v/best.safetensors: a pix2vox model; --run/--checkpoint takes a 3d-nvs model" eval --run "$d/p2v" --data "$d/data"
refused ".*/nvs/best.safetensors: a 3d-nvs model; --pix2vox takes a pix2vox model" eval --run "$d/nvs" --pix2vox "$d/nvs" --data "$d/data"
refused ".*/data: no best.safetensors or last.safetensors" eval --run "$d/data" --data "$d/data"
refused "--threshold 0.450000: not one of the protocol's" eval --run "$d/nvs" --data "$d/data" --threshold 0.45
sed 's/"views": 3,/"views": 4,/' "$d/pix2vox.json" >"$d/pix2vox4.json"
run "$d/log" train --data "$d/data" --preset "$d/pix2vox4.json" --out "$d/p4" --max-steps 1
refused ".*/p4/last.safetensors: its views, image size or voxels \(4, " eval --run "$d/nvs" --pix2vox "$d/p4" --data "$d/data"
cp -r "$d/data" "$d/notest"
sed -i 's/"split": "test"/"split": "train"/' "$d/notest/index.json"
refused ".*/notest: the test split has no objects" eval --run "$d/nvs" --data "$d/notest"
echo "OK"
