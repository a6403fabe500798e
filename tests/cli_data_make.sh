#!/usr/bin/env bash
# `nvs data make`, `nvs render`, `nvs voxelize` as a user runs them: the store's layout, same
# seed -> same bytes, resuming after a killed run, failures listed with a non-zero exit.
set -euo pipefail
source "$(dirname "$0")/cli_lib.sh"

make_args=(--categories chair,airplane --per-category 2 --size 32)
"$nvs" data make --out "$d/a" "${make_args[@]}" >"$d/log" 2>&1 || { cat "$d/log"; fail "data make"; }
cat "$d/log"; novalidation "$d/log"
grep -q "data make: 4 objects in .* (4 made, 0 already complete, 0 failed), 44 views rendered" "$d/log" || fail "summary"
[ "$(grep -c '"id"' "$d/a/index.json")" = 4 ] || fail "index.json does not list 4 objects"
for o in "$d"/a/chair/* "$d"/a/airplane/*; do
  for f in model.obj model.mtl model.binvox views.json 00.png 10.png; do [ -s "$o/$f" ] || fail "$o/$f missing"; done
  [ ! -e "$o/11.png" ] || fail "$o has a 12th view"
done

# The same request again, elsewhere: the same bytes.
"$nvs" data make --out "$d/b" "${make_args[@]}" >"$d/log" 2>&1 || { cat "$d/log"; fail "second data make"; }
diff -r "$d/a" "$d/b" || fail "same seed, different bytes"

# A run killed half way leaves a .tmp- directory and misses objects; a rerun completes it.
victim=$(ls -d "$d"/b/chair/* | head -1)
rm -rf "$victim"
mkdir -p "$d/b/chair/.tmp-$(basename "$victim")" && echo partial >"$d/b/chair/.tmp-$(basename "$victim")/00.png"
"$nvs" data make --out "$d/b" "${make_args[@]}" >"$d/log" 2>&1 || { cat "$d/log"; fail "resumed data make"; }
grep -q "(1 made, 3 already complete, 0 failed)" "$d/log" || { cat "$d/log"; fail "resume summary"; }
[ -z "$(find "$d/b" -name '.tmp-*')" ] || fail "a temporary object directory was left"
diff -r "$d/a" "$d/b" || fail "resumed dataset differs"

# Adding to a store made with other settings is refused before anything is written.
if "$nvs" data make --out "$d/b" --categories chair --per-category 2 --size 48 >"$d/log" 2>&1; then fail "a store of 32 px accepted 48 px objects"; fi
grep -q "^nvs: error: .*/b: holds objects made with 11 views of 32 px and 32^3 voxels, not 11 views of 48 px" "$d/log" || { cat "$d/log"; fail "settings message"; }
diff -r "$d/a" "$d/b" || fail "a refused run changed the store"

# Unknown category: one line, exit 1, nothing made.
if "$nvs" data make --out "$d/c" --categories chair,spaceship >"$d/log" 2>&1; then fail "unknown category accepted"; fi
grep -q "^nvs: error: --categories: unknown category 'spaceship' (known: airplane, bench" "$d/log" || { cat "$d/log"; fail "unknown category message"; }

# A user's meshes: a cube as OBJ renders and voxelizes; a corrupt STL is named in the error.
cat >"$d/cube.obj" <<'OBJ'
v -1 -1 -1
v 1 -1 -1
v 1 1 -1
v -1 1 -1
v -1 -1 1
v 1 -1 1
v 1 1 1
v -1 1 1
f 1 4 3 2
f 5 6 7 8
f 1 2 6 5
f 4 8 7 3
f 1 5 8 4
f 2 3 7 6
OBJ
"$nvs" render "$d/cube.obj" --out "$d/cube" --size 32 >"$d/log" 2>&1 || { cat "$d/log"; fail "render"; }
novalidation "$d/log"
[ -s "$d/cube/00.png" ] && [ -s "$d/cube/10.png" ] && [ -s "$d/cube/views.json" ] || fail "render outputs"
"$nvs" voxelize "$d/cube.obj" --out "$d/cube.binvox" --res 16 >"$d/log" 2>&1 || { cat "$d/log"; fail "voxelize"; }
grep -q "16^3, 4096 occupied (100.0%)" "$d/log" || { cat "$d/log"; fail "a unit cube fills its grid"; }
head -c 60 "$d/cube.binvox" | grep -aq "^translate -1 -1 -1" || fail "binvox translate is not the mesh's own corner"
head -c 60 "$d/cube.binvox" | grep -aq "^scale 2" || fail "binvox scale is not the mesh's own size"
head -c 100 /dev/urandom >"$d/bad.stl"
if "$nvs" voxelize "$d/bad.stl" --out "$d/bad.binvox" >"$d/log" 2>&1; then fail "corrupt STL accepted"; fi
grep -q "^nvs: error: .*bad.stl: " "$d/log" || { cat "$d/log"; fail "corrupt STL message"; }

# ShapeNetCore import: a good object and a truncated one; the good one is made, the bad one
# listed, exit non-zero.
mkdir -p "$d/sn/03001627/good" "$d/sn/03001627/bad" "$d/sn/99999999/other"
cp "$d/cube.obj" "$d/sn/03001627/good/model.obj"
head -c 40 "$d/cube.obj" >"$d/sn/03001627/bad/model.obj"; echo "f 1 2 9" >>"$d/sn/03001627/bad/model.obj"
if "$nvs" data make --out "$d/imported" --shapenet "$d/sn" --size 32 >"$d/log" 2>&1; then cat "$d/log"; fail "a failed object gave exit 0"; fi
cat "$d/log"; novalidation "$d/log"
grep -q "(1 made, 0 already complete, 1 failed)" "$d/log" || fail "import summary"
grep -q "chair/bad: .*model.obj" "$d/log" || fail "the failure does not name the object and its file"
[ -s "$d/imported/chair/good/model.binvox" ] || fail "the good object was not imported"
grep -q '"good"' "$d/imported/index.json" && ! grep -q '"bad"' "$d/imported/index.json" || fail "index.json lists the wrong objects"
echo "cli_data_make: ok"
