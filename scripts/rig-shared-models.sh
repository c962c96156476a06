#!/usr/bin/env bash
# Rigs every model of the shared set as a bare mesh (armo rig ignores the rig a file carries), with
# the default method and model, then checks every output with gltf-validator and three.js.
# Usage: scripts/rig-shared-models.sh [SHARED_DIR] [OUT_DIR] [armo rig options...]
set -euo pipefail
cd "$(dirname "$0")/.."
shared="${1:-${ARMO_SHARED_RIGGED:-../shared/data/rigged}}"
out="${2:-target/rig-shared}"
shift $(( $# > 2 ? 2 : $# ))
armo=target/release/armo
rm -rf "$out" && mkdir -p "$out"
failed=0
SECONDS=0
while IFS=, read -r id file _; do
  dest="$out/${id//\//__}.glb"
  if ! "$armo" rig "$shared/$file" -o "$dest" "$@" 2>"$dest.err"; then
    failed=$((failed + 1)); echo "failed: $file: $(cat "$dest.err")"
  fi
done < <(tail -n +2 "$shared/manifest.csv")
echo "rigged $(ls "$out"/*.glb | wc -l) models ($failed failed) in ${SECONDS} s"
node tests/js/check_glb.mjs "$out"/*.glb > "$out/check.jsonl"
python3 - "$out/check.jsonl" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
bad = [r for r in rows if r["errors"] or not r["skinnedMeshes"]]
print(f"{len(rows)} GLBs checked: {len(bad)} with validator errors or no skinned mesh in three.js, "
      f"{sum(1 for r in rows if r['warnings'])} with warnings")
for r in bad:
    print(r["file"], r["messages"][:3])
sys.exit(1 if bad else 0)
PY
