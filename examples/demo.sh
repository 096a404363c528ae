#!/usr/bin/env bash
# The main job of `make demo`: render the demo scene with the built-in sampler, inspect it,
# and pull a matte and a keyable image out of it. Needs nothing but the build.
set -euo pipefail
build=${1:-build}
here=$(cd "$(dirname "$0")/.." && pwd)
idmatte="$build/bin/idmatte"
out=${2:-$here/demo}
mkdir -p "$out"
out=$(cd "$out" && pwd)

echo "== rendering examples/demo.json"
"$idmatte" --render "$here/examples/demo.json" -o "$out/render.exr"
echo "== idmatte demo/render.exr --info"
"$idmatte" "$out/render.exr" --info
echo "== matte of bunny1:* and the keyable image"
"$idmatte" "$out/render.exr" --layer CryptoObject --matte 'bunny1:*' \
    -o "$out/matte.exr" -o "$out/matte.png"
"$idmatte" "$out/render.exr" --layer CryptoObject --keyable -o "$out/keyable.exr"
# A picture of the keyable image (its B channel is the id, so only the R, G colours read): the
# Keyable node of the graph examples/keyable.json.
"$idmatte" --graph "$here/examples/keyable.json" --set "src.file=$out/render.exr" -o "$out/keyable.png"
"$idmatte" "$out/render.exr" --layer CryptoObject --preview:mode=colors -o "$out/preview.png"
echo "== bunny2 graded warmer through its matte: the node graph examples/comp.json"
# comp.json reads ../demo/render.exr (relative to itself); --set points it at this run's render.
"$idmatte" --graph "$here/examples/comp.json" --set "src.file=$out/render.exr" -o "$out/graded.png"
echo "== split by holdouts, merged back: the plus merge is the full render"
"$idmatte" --render:holdout='bunny1:*' "$here/examples/demo.json" -o "$out/no_bunny1.exr"
"$idmatte" --render:holdout='set:*, bunny2:*, flower:*' "$here/examples/demo.json" -o "$out/bunny1_only.exr"
"$idmatte" "$out/no_bunny1.exr" "$out/bunny1_only.exr" --cryptomerge:mode=plus -o "$out/merged.exr"
"$idmatte" "$out/merged.exr" --layer CryptoObject --preview:mode=colors -o "$out/merged.png"
echo
echo "demo outputs:"
ls -1 "$out" | sed "s|^|  $out/|"
