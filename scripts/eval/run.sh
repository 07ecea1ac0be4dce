#!/usr/bin/env bash
# plumb against OpenCV's cv::Stitcher and Hugin, end to end (scripts/eval/peers.py).
#   run.sh --quick [--build DIR]   one 12-view synthetic set, all tools; fails unless every tool
#                                  ran and plumb's scores are within bounds (ctest eval_quick).
#                                  Output in DIR/eval-peers/quick.
#   run.sh --full  [--build DIR]   every synthetic set and real sequence; writes results/peers.md
#                                  and results/peers_contact.png (scratch in DIR/eval-peers/full);
#                                  a tool step is stopped after 600 s (peers.py --timeout).
# DIR (default build) must hold the targets plumb and opencv_stitch.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"

mode=""
build="$root/build"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --quick | --full) mode="${1#--}" ;;
    --build)
      [[ $# -ge 2 ]] || { echo "run.sh: --build needs a folder" >&2; exit 2; }
      build="$2"
      shift
      ;;
    *) echo "usage: run.sh --quick|--full [--build DIR]" >&2; exit 2 ;;
  esac
  shift
done
[[ -n "$mode" ]] || { echo "usage: run.sh --quick|--full [--build DIR]" >&2; exit 2; }

missing=()
for tool in pto_gen cpfind cpclean autooptimiser pano_modify nona enblend pano_trafo; do
  command -v "$tool" >/dev/null || missing+=("$tool")
done
if [[ ${#missing[@]} -gt 0 ]]; then
  echo "run.sh: Hugin tools missing (${missing[*]}): run scripts/setup.sh (installs hugin-tools" \
    "and enblend)" >&2
  exit 1
fi
[[ -x /usr/bin/time ]] || { echo "run.sh: /usr/bin/time missing: apt-get install time" >&2; exit 1; }
python=/usr/bin/python3
if ! "$python" -c "import numpy, matplotlib, PIL" 2>/dev/null; then
  echo "run.sh: $python lacks numpy, matplotlib or PIL: run scripts/setup.sh" >&2
  exit 1
fi
for binary in app/plumb eval/opencv_stitch; do
  if [[ ! -x "$build/$binary" ]]; then
    echo "run.sh: $build/$binary missing: ninja -C $build plumb opencv_stitch" >&2
    exit 1
  fi
done

start=$(date +%s)
if [[ "$mode" == quick ]]; then
  "$python" "$root/scripts/eval/peers.py" --quick --build "$build" \
    --work "$build/eval-peers/quick" --out "$build/eval-peers/quick"
else
  "$python" "$root/scripts/eval/peers.py" --build "$build" --work "$build/eval-peers/full" \
    --out "$root/results"
fi
echo "run.sh --$mode: done in $(($(date +%s) - start)) s"
