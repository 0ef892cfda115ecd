#!/usr/bin/env bash
# Remakes the README's pictures with Relief's own commands, so anyone can: run it from anywhere,
# with the asset corpus at assets/corpus (or RELIEF_ASSETS) and Mesa's GL (no GPU needed).
set -euo pipefail
cd "$(dirname "$0")/../.."
assets=${RELIEF_ASSETS:-assets/corpus}
out=docs/images
cargo build --release -q
relief=target/release/relief
size=(--backend gl --width 960 --height 540)

"$relief" render "${size[@]}" --out "$out/demo.png"
"$relief" render "$assets/gltf/DamagedHelmet/glTF/DamagedHelmet.gltf" "${size[@]}" --out "$out/helmet.png"
"$relief" render --demo lights --lights 1024 --view light-count "${size[@]}" --msaa 1 --out "$out/light-count.png"
# The viewer with its panel, through its own screenshot of frame 40 (panel included), on a virtual
# display when there is no display (apt-get install -y xvfb).
if [ -z "${DISPLAY:-}" ] && command -v Xvfb >/dev/null; then
    Xvfb :97 -screen 0 1280x800x24 -nolisten tcp >/dev/null 2>&1 &
    xvfb=$!
    trap 'kill $xvfb' EXIT
    sleep 1
    export DISPLAY=:97
fi
shots=$(mktemp -d)
"$relief" view examples/walk_room.lua "${size[@]}" --screenshot-dir "$shots" --screenshot-frame 40 >/dev/null
mv "$shots/relief-view-0001.png" "$out/viewer.png"
rmdir "$shots"
# Table 2's picture is the benchmark's own output (1920×1080 frames, quarter-size tiles).
(cd "$out" && "../../$relief" bench --suite surface-detail --backend gl --frames 3 >/dev/null)
echo "remade the pictures in $out"
