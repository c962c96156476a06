#!/usr/bin/env bash
# Motion transfer on the shared models that carry animations (docs/RESULTS.md, "Motion
# transfer"): each model's first clip, baked to per-frame vertices, is the source; two targets
# follow it: the model with its own rig (the control) and the bare mesh rigged by `armo rig`.
# Prints the mean per-frame vertex error per target and checks every animated GLB with
# gltf-validator and three.js.
# Usage: scripts/transfer-shared-models.sh [SHARED_DIR] [OUT_DIR] [armo transfer options...]
set -euo pipefail
cd "$(dirname "$0")/.."
shared="${1:-${ARMO_SHARED_RIGGED:-../shared/data/rigged}}"
out="${2:-target/transfer-shared}"
shift $(( $# > 2 ? 2 : $# ))
armo=target/release/armo
rm -rf "$out" && mkdir -p "$out/rigged" "$out/gt" "$out/armo"
SECONDS=0
python3 - "$shared/manifest.csv" > "$out/animated.csv" <<'PY'
import csv, re, sys
for row in csv.DictReader(open(sys.argv[1])):
    m = re.search(r"animations=(\d+)", row["notes"])
    if m and int(m.group(1)) > 0:
        print(f'{row["id"]},{row["file"]},{row["category"]}')
PY
failed=0
while IFS=, read -r id file category; do
  name="${id//\//__}"
  if ! "$armo" rig "$shared/$file" -o "$out/rigged/$name.glb" 2>"$out/rigged/$name.err"; then
    failed=$((failed + 1)); echo "rig failed: $file: $(cat "$out/rigged/$name.err")"; continue
  fi
  for target in gt armo; do
    input="$shared/$file"; [ "$target" = armo ] && input="$out/rigged/$name.glb"
    if ! "$armo" transfer --source "$shared/$file" --target "$input" -o "$out/$target/$name.glb" --json "$@" \
        2>"$out/$target/$name.err" | sed "s|^{|{\"id\":\"$id\",\"category\":\"$category\",|" >> "$out/$target.jsonl"; then
      failed=$((failed + 1)); echo "transfer failed ($target): $file: $(cat "$out/$target/$name.err")"
    fi
  done
done < "$out/animated.csv"
# Across meshes (the matched path): a clip of one model onto a related model, by its own rig
# and rigged by armo.
for pair in quaternius_monsters/flying_alpaking:quaternius_monsters/flying_alpaking_evolved \
    quaternius_monsters/flying_armabee:quaternius_monsters/flying_armabee_evolved \
    luanti_dmobs/panda:luanti_dmobs/panda1 luanti_mobs_mc/mobs_mc_zombie:luanti_mobs_mc/mobs_mc_villager_zombie \
    luanti_animalia/animalia_wolf:luanti_animalia/animalia_fox luanti_mobs_mc/mobs_mc_skeleton:luanti_mobs_mc/mobs_mc_stray; do
  a="${pair%%:*}"; b="${pair#*:}"
  for target in gt armo; do
    input="$shared/$b.glb"; [ "$target" = armo ] && input="$out/rigged/${b//\//__}.glb"
    "$armo" transfer --source "$shared/$a.glb" --target "$input" -o "$out/$target/${b//\//__}_from_${a##*/}.glb" --json "$@" \
      2>/dev/null | sed "s|^{|{\"pair\":\"$a -> $b\",\"rig\":\"$target\",|" >> "$out/pairs.jsonl" || failed=$((failed + 1))
  done
done
echo "$(wc -l < "$out/animated.csv") animated models, $failed failures, ${SECONDS} s"
node tests/js/check_glb.mjs "$out"/gt/*.glb "$out"/armo/*.glb > "$out/check.jsonl"
python3 - "$out" <<'PY'
import json, sys, statistics as st
out = sys.argv[1]
checks = [json.loads(l) for l in open(f"{out}/check.jsonl")]
bad = [c for c in checks if c["errors"] or not c["skinnedMeshes"] or not any(k["name"] == "transfer" for k in c["clips"])]
print(f"{len(checks)} animated GLBs checked: {len(bad)} with validator errors, no skinned mesh or no transfer clip")
for c in bad:
    print(c["file"], c["messages"][:3])
print("| target | models | mean error % | median % | worst % | standing still % |")
print("|---|---|---|---|---|---|")
for target in ["gt", "armo"]:
    rows = [json.loads(l) for l in open(f"{out}/{target}.jsonl")]
    e = [r["mean_error_percent"] for r in rows]
    s = [r["still_error_percent"] for r in rows]
    print(f"| {target} | {len(rows)} | {st.mean(e):.2f} | {st.median(e):.2f} | {max(e):.2f} | {st.mean(s):.2f} |")
print("| source → target | correspondence | own rig % | armo's rig % | standing still % |")
print("|---|---|---|---|---|")
pairs = {}
for r in map(json.loads, open(f"{out}/pairs.jsonl")):
    pairs.setdefault(r["pair"], {})[r["rig"]] = r
for pair, r in pairs.items():
    print(f"| {pair} | {r['gt']['correspondence']} | {r['gt']['mean_error_percent']:.2f} | {r['armo']['mean_error_percent']:.2f} | {r['gt']['still_error_percent']:.2f} |")
sys.exit(1 if bad else 0)
PY
