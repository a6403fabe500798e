#!/usr/bin/env bash
# `nvs select` and `nvs reconstruct` as a user runs them, on a checkpoint of a tiny config
# trained for two steps: select's table and JSON (p sums to 1, the chosen view is its argmax,
# the same p both ways), reconstruct's binvox and preview, a pix2vox checkpoint in both, and
# every bad input refused in one line naming it.
set -euo pipefail
source "$(dirname "$0")/cli_lib.sh"
alone() {  # alone PATTERN ARGS...: refused, and the error is the only line printed
  refused "$@"
  [ "$(grep -c . "$d/log")" = 1 ] || { cat "$d/log"; fail "more than one line from: nvs ${*:2}"; }
}

run "$d/log" data make --out "$d/data" --categories chair,table --per-category 2 --size 32
run "$d/log" train --data "$d/data" --preset "$tiny" --out "$d/run" --max-steps 2 --batch 1
ckpt=$d/run/last.safetensors
[ -s "$ckpt" ] || { cat "$d/log"; fail "no checkpoint"; }
object=$(ls -d "$d"/data/chair/* | head -1)

# select: the table sorted by p, the chosen view, the time; JSON with the same p.
run "$d/select.txt" select --checkpoint "$ckpt" --image "$object/00.png"
cat "$d/select.txt"
grep -Eq "^chosen: view [0-2] \(azimuth [0-9]+, elevation [0-9]+\), p = 0\.[0-9]+" "$d/select.txt" || fail "no chosen view line"
grep -Eq "^time: [0-9.]+ ms \(" "$d/select.txt" || fail "no time line"
[ "$(grep -Ec '^ +[1-3] +[0-2] +[0-9]+ +[0-9]+ +[01]\.[0-9]+$' "$d/select.txt")" = 3 ] || fail "the table does not list the 3 views"
run "$d/select.json" select --checkpoint "$ckpt" --image "$object/00.png" --json
cat "$d/select.json"
/usr/bin/python3 - "$d/select.json" "$d/select.txt" <<'PY' || fail "select's JSON"
import json, re, sys
j = json.loads(open(sys.argv[1]).read())
p = j["probabilities"]
assert len(p) == 3 and all(0 <= x <= 1 for x in p), p
assert abs(sum(p) - 1) < 1e-4, sum(p)
best = max(range(3), key=lambda i: p[i])
assert j["chosen"]["index"] == best and j["ranking"][0] == best, j
assert sorted(j["ranking"]) == [0, 1, 2] and all(p[a] >= p[b] for a, b in zip(j["ranking"], j["ranking"][1:])), j
views = [(0, 0), (60, 0), (120, 0)]  # the first entries of the view table
assert (j["chosen"]["azimuth"], j["chosen"]["elevation"]) == views[best], j
assert j["chosen"]["p"] == p[best] and j["ms"] > 0, j
rows = [l.split() for l in open(sys.argv[2]) if re.match(r"^ +[1-3] +[0-2] ", l)]
for r in rows:  # the table's p is JSON's, rounded
    assert abs(float(r[4]) - p[int(r[1])]) < 1e-6, (r, p)
PY
# Any size: the object rendered again at 64 px is resized to the model's 28 px.
run "$d/log" render "$object/model.obj" --out "$d/big" --size 64
run "$d/log" select --checkpoint "$ckpt" --image "$d/big/00.png"
grep -q "(64x64, prepared at 28 px)" "$d/log" || { cat "$d/log"; fail "a 64 px image"; }

# reconstruct: binvox over the unit cube, and the preview.
run "$d/rec.txt" reconstruct --checkpoint "$ckpt" --images "$object/00.png" "$object/02.png" --views 0 2 --out "$d/vox.binvox" --png "$d/vox.png"
cat "$d/rec.txt"
grep -q "views 0 (azimuth 0, elevation 0) and 2 (azimuth 120, elevation 0)" "$d/rec.txt" || fail "the views are not reported"
grep -Eq "vox.binvox: 32\^3, [0-9]+ occupied \([0-9.]+%\) at threshold 0.30" "$d/rec.txt" || fail "no occupancy line"
[ "$(head -c 9 "$d/vox.binvox")" = "#binvox 1" ] || fail "not a binvox file"
head -c 80 "$d/vox.binvox" | grep -aq "^dim 32 32 32" || fail "binvox dim"
head -c 80 "$d/vox.binvox" | grep -aq "^translate -0.5 -0.5 -0.5" || fail "binvox translate is not the unit cube's corner"
head -c 80 "$d/vox.binvox" | grep -aq "^scale 1" || fail "binvox scale is not the unit cube's"
/usr/bin/python3 - "$d/vox.binvox" "$d/rec.txt" <<'PY' || fail "binvox body"
import re, sys
b = open(sys.argv[1], "rb").read()
body = b[b.index(b"data\n") + 5:]
pairs = list(zip(body[0::2], body[1::2]))
assert len(body) % 2 == 0 and all(v in (0, 1) and 1 <= n <= 255 for v, n in pairs)
assert sum(n for _, n in pairs) == 32 ** 3
occupied = int(re.search(r"32\^3, (\d+) occupied", open(sys.argv[2]).read()).group(1))
assert sum(n for v, n in pairs if v) == occupied
PY
[ "$(head -c 8 "$d/vox.png" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] || fail "the preview is not a PNG"
# Everything at or above 0: the full cube; the threshold is what decides the occupancy.
run "$d/log" reconstruct --checkpoint "$ckpt" --images "$object/00.png" "$object/02.png" --views 0 2 --out "$d/full.binvox" --threshold 0
grep -q "32^3, 32768 occupied (100.0%) at threshold 0.00" "$d/log" || { cat "$d/log"; fail "threshold 0"; }

# A pix2vox checkpoint: reconstruct works, select has no NVS-Net to run.
sed 's/"base": "small"/"base": "pix2vox"/' "$tiny" >"$d/tiny-p2v.json"
run "$d/log" train --data "$d/data" --preset "$d/tiny-p2v.json" --out "$d/p2v" --max-steps 1 --batch 1
run "$d/log" reconstruct --checkpoint "$d/p2v/last.safetensors" --images "$object/00.png" "$object/01.png" --views 0 1 --out "$d/p2v.binvox"
grep -q "(pix2vox, step 1)" "$d/log" || { cat "$d/log"; fail "pix2vox reconstruct"; }
alone ".*/p2v/last.safetensors: a pix2vox-preset checkpoint has no NVS-Net to select views with" \
  select --checkpoint "$d/p2v/last.safetensors" --image "$object/00.png"

# Bad input, each one line naming the file or the option, exit 1.
rec=(--images "$object/00.png" "$object/01.png" --views 0 1 --out "$d/bad.binvox")
alone ".*/none.safetensors: " select --checkpoint "$d/none.safetensors" --image "$object/00.png"
head -c 1000 "$ckpt" >"$d/cut.safetensors"
alone ".*/cut.safetensors: " select --checkpoint "$d/cut.safetensors" --image "$object/00.png"
alone ".*/cut.safetensors: " reconstruct --checkpoint "$d/cut.safetensors" "${rec[@]}"
alone ".*/none.png: no such image file" select --checkpoint "$ckpt" --image "$d/none.png"
alone ".*/tiny_model.json: not a PNG or JPEG image" select --checkpoint "$ckpt" --image "$tiny"
alone ".*/none.png: no such image file" reconstruct --checkpoint "$ckpt" --images "$object/00.png" "$d/none.png" --views 0 1 --out "$d/bad.binvox"
alone ".*/tiny_model.json: not a PNG or JPEG image" reconstruct --checkpoint "$ckpt" --images "$tiny" "$object/00.png" --views 0 1 --out "$d/bad.binvox"
alone "--images: 1 given; two images expected" reconstruct --checkpoint "$ckpt" --images "$object/00.png" --views 0 1 --out "$d/bad.binvox"
alone "--images: 3 given; two images expected" reconstruct --checkpoint "$ckpt" --images "$object/00.png" "$object/01.png" "$object/02.png" --views 0 1 --out "$d/bad.binvox"
alone "--views: '3' is not a view index of the model \(0 to 2\)" reconstruct --checkpoint "$ckpt" "${rec[@]:0:3}" --views 0 3 --out "$d/bad.binvox"
alone "--views: '-1' is not a view index" reconstruct --checkpoint "$ckpt" "${rec[@]:0:3}" --views -1 0 --out "$d/bad.binvox"
alone "--views: 'x' is not a view index" reconstruct --checkpoint "$ckpt" "${rec[@]:0:3}" --views x 0 --out "$d/bad.binvox"
alone "--views: 1 given; two view indices expected" reconstruct --checkpoint "$ckpt" "${rec[@]:0:3}" --views 0 --out "$d/bad.binvox"
alone ".*/nodir/v.binvox: cannot write \(no such directory" reconstruct --checkpoint "$ckpt" "${rec[@]:0:6}" --out "$d/nodir/v.binvox"
alone ".*/nodir/v.png: cannot write \(no such directory" reconstruct --checkpoint "$ckpt" "${rec[@]}" --png "$d/nodir/v.png"
alone ".*/data: cannot write \(it is a directory\)" reconstruct --checkpoint "$ckpt" "${rec[@]:0:6}" --out "$d/data"
[ ! -e "$d/bad.binvox" ] || fail "a refused reconstruct wrote its output"
echo "cli_infer: ok"
