#!/usr/bin/env bash
# Renders a camera path offline (`bendray render SCENE --path FILE`, docs/viewer.md) and
# makes an animated GIF of its frames with Debian's ffmpeg, which tools/setup.sh installs
# here when it is missing (nothing else needs it). The README's flight:
#   tools/flight_gif.sh scenes/demo.toml tests/viewer/flights/demo.toml docs/images/demo_flight.gif
# Usage: tools/flight_gif.sh SCENE PATH OUT.gif [WIDTH HEIGHT [BACKEND]]
# (default 240x136, cpu). The GIF plays at the path's fps and loops; it is written next to
# OUT and moved over it when complete.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ $# -lt 3 ]; then
  echo "usage: tools/flight_gif.sh SCENE PATH OUT.gif [WIDTH HEIGHT [BACKEND]]" >&2
  exit 2
fi
scene="$1" path="$2" out="$3"
width="${4:-240}" height="${5:-136}" backend="${6:-cpu}"
case "$out" in
  *.gif) ;;
  *) echo "tools/flight_gif.sh: the output must be a .gif, not '$out'" >&2; exit 2 ;;
esac
for f in "$scene" "$path"; do
  [ -f "$f" ] || { echo "tools/flight_gif.sh: no such file '$f'" >&2; exit 2; }
done
BENDRAY_SETUP_EXTRA=ffmpeg BENDRAY_SKIP_ASSETS="${BENDRAY_SKIP_ASSETS:-1}" bash "$root/tools/setup.sh"
if [ ! -f "$root/build/release/CMakeCache.txt" ]; then
  (cd "$root" && cmake --preset release >/dev/null)
fi
cmake --build "$root/build/release" --parallel "$(nproc)" --target bendray >/dev/null
frames="$(mktemp -d)"
trap 'rm -rf "$frames" "$out.partial.gif"' EXIT
"$root/build/release/bendray" render "$scene" --path "$path" --backend "$backend" \
  --width "$width" --height "$height" --quiet -o "$frames/f%04d.png" >/dev/null
fps="$(sed -n 's/^[[:space:]]*fps[[:space:]]*=[[:space:]]*\([0-9.]*\).*/\1/p' "$path" | head -n 1)"
# One palette for the whole flight (frame-to-frame differences weigh most), ordered dither.
ffmpeg -loglevel error -y -framerate "${fps:-30}" -i "$frames/f%04d.png" \
  -vf "split[a][b];[a]palettegen=max_colors=128:stats_mode=diff[p];[b][p]paletteuse=dither=bayer:bayer_scale=3" \
  -loop 0 "$out.partial.gif"
mv "$out.partial.gif" "$out"
echo "$out"
