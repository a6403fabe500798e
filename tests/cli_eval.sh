#!/usr/bin/env bash
# `nvs eval` as a user runs it: a tiny 3d-nvs run and a tiny pix2vox run on a tiny generated
# dataset, evaluated on the test split (the threshold chosen on the validation split): the
# report, its figures, the JSON with every number of the table; Pix3D's real-image protocol on a
# fixture in its layout made from the test objects (tests/make_pix3d_fixture.py); and the
# refusals: no model, a model of the wrong mode on either side, models of different view sets,
# an empty split, a threshold outside the protocol's, Pix3D with the wrong flags. And sequential
# selection (--views) on a run trained on sets of seen views.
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

# Sequential selection: a run trained on sets of 1 or 2 seen views, all 3 views taken one at a
# time. At 1 view every selector has the base alone, at 3 every selector has all 3 views; at 2
# the greedy oracle is the best of the candidates.
sed 's/"training": {/"training": {"seen_views": 2, /' "$tiny" >"$d/seq.json"
run "$d/log" train --data "$d/data" --preset "$d/seq.json" --out "$d/seq" --epochs 1
grep -q '"seen_views": 2' "$d/seq/config.json" || fail "seen_views not in the run's config"
run "$d/log" eval --run "$d/seq" --data "$d/data" --bases 1 --views 3 --out "$d/e4"
cat "$d/log"
[ -s "$d/e4/sequential.png" ] || fail "sequential.png missing"
grep -q "^## Sequential selection" "$d/e4/report.md" || fail "no sequential section in report.md"
grep -Eq "^- (holds|does not hold): sequential selection: 3d-nvs - random above 0" "$d/e4/report.md" || fail "sequential claim"
grep -q "^| views | 3d-nvs | random | farthest | oracle |" "$d/log" || fail "the sequential table is not printed"
python3 - "$d/e4/eval.json" <<'PY' || fail "sequential curves inconsistent"
import json, sys
q = json.load(open(sys.argv[1]))["sequential"]
assert q["views"] == [1, 2, 3], q["views"]
m = {k: v["iou"] for k, v in q["methods"].items()}
assert sorted(m) == ["3d-nvs", "farthest", "oracle", "random"], m
for n in (0, 2):
    assert max(c[n] for c in m.values()) - min(c[n] for c in m.values()) < 1e-9, (n, m)
assert all(m["oracle"][1] >= c[1] - 1e-12 for c in m.values()), m
for v in q["methods"].values():
    assert all(lo <= x + 1e-12 and x <= hi + 1e-12 for x, (lo, hi) in zip(v["iou"], v["ci95"])), v
assert set(q["paired_differences"]) == {"3d-nvs - random", "3d-nvs - farthest"}, q
PY
refused "eval: --views 1: sequential selection takes at least 2 views" eval --run "$d/seq" --data "$d/data" --views 1
refused ".*/seq/best.safetensors: --views 4 but the model has 3 views" eval --run "$d/seq" --data "$d/data" --views 4
refused "eval: --views takes views one at a time" eval --run "$d/seq" --pix3d "$d/data" --views 2
sed 's/"training": {/"training": {"seen_views": 3, /' "$tiny" >"$d/seq3.json"
refused ".*/seq3.json: 'training.seen_views' is 3 but must leave a view unseen of the 3" train --data "$d/data" --preset "$d/seq3.json" --out "$d/seq3"

# Pix3D: photographs of each test object at views 0 and 2 of the model's 3 (view 1 unavailable),
# a second photograph at view 0 of the first object and a model seen from one view only, both
# left out; every selector chooses among the available views.
python3 "$(dirname "$0")/make_pix3d_fixture.py" "$d/data" "$d/pix3d" 0,2 >/dev/null
tests=$(grep -c '"split": "test"' "$d/data/index.json")
run "$d/log" eval --run "$d/nvs" --pix3d "$d/pix3d" --out "$d/e3"
cat "$d/log"
grep -q "eval: pix3d: $((2 * tests)) photographs of $tests 3D models at 3 views (left out: 1 at a view taken already, 1 model(s) seen from one view only)" "$d/log" ||
  fail "pix3d summary line"
grep -q '"split": "pix3d"' "$d/e3/eval.json" || fail "pix3d split"
grep -q "0.3: Pix3D has no validation split" "$d/e3/report.md" || fail "pix3d threshold source"
python3 - "$d/e3/eval.json" <<'PY' || fail "a selector chose an unavailable view, or the rank curve is not over the 2 available views"
import json, sys
j = json.load(open(sys.argv[1]))
assert all(c[1] == 0 for c in j["view_choice"].values()), j["view_choice"]
assert len(j["rank_curve"]) == 2 and "rank-3" not in j["methods"], j["rank_curve"]
PY
refused "eval: give the images as one of --data DIR or --pix3d DIR" eval --run "$d/nvs"
refused ".*/data: not a Pix3D dataset" eval --run "$d/nvs" --pix3d "$d/data"
mkdir "$d/nojson" && cp -r "$d/pix3d/img" "$d/nojson/"
refused ".*/nojson: not a dataset: looked for index.json .* and pix3d.json \(Pix3D\)" eval --run "$d/nvs" --pix3d "$d/nojson"
refused "eval: --pix2vox compares fixed view pairs" eval --run "$d/nvs" --pix2vox "$d/p2v" --pix3d "$d/pix3d"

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
