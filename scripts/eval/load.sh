#!/usr/bin/env bash
# Load test (issue 9): one folder of ROWS x VIEWS synthetic views with gravity sidecars, cut by
# `plumb synth` out of one equirectangular panorama, stitched by `plumb stitch` under
# /usr/bin/time -v; prints images, registered, wall time, each stage's seconds (report.json) and
# the peak resident memory against the compositing bound (1.5 GB). Exit 1 when the run fails or
# the peak exceeds the bound.
#   load.sh [--build DIR] [--plumb BINARY] [--work DIR] [--source PANO|procedural:SEED]
#           [--rows R] [--views N] [--size WxH] [--fov-deg F] [--pitch0-deg P] [--width PX]
#           [--threads T] [--timeout S] [--keep]
# Defaults: DIR = build, 3 rows x 100 views of 640x480 at 50 deg from
# ../shared/data/equirect/pannellum_examplepano.jpg, rows 30 deg apart centred at P = -15 deg
# (below the horizon: that panorama's sky has no texture at all), a 4000 px wide panorama, all
# cores. The set is made once in WORK/set (default DIR/eval-load) and reused while its
# parameters are unchanged.
# --timeout stops the stitch after S seconds (the table then shows what it reached).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"

build="$root/build"
plumb=""
work=""
source="$root/../shared/data/equirect/pannellum_examplepano.jpg"
rows=3
views=100
size=640x480
fov=50
pitch0=-15
width=4000
threads=0
timeout_s=0
keep=0
limit_mb=1536
usage="usage: load.sh [--build DIR] [--plumb BINARY] [--work DIR] [--source PANO] [--rows R]"
usage+=" [--views N] [--size WxH] [--fov-deg F] [--pitch0-deg P] [--width PX] [--threads T]"
usage+=" [--timeout S]"
usage+=" [--keep]"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --keep) keep=1 ;;
    --build | --plumb | --work | --source | --rows | --views | --size | --fov-deg | --pitch0-deg | \
      --width | --threads | --timeout)
      [[ $# -ge 2 ]] || { echo "load.sh: $1 needs a value" >&2; exit 2; }
      case "$1" in
        --build) build="$2" ;;
        --plumb) plumb="$2" ;;
        --work) work="$2" ;;
        --source) source="$2" ;;
        --rows) rows="$2" ;;
        --views) views="$2" ;;
        --size) size="$2" ;;
        --fov-deg) fov="$2" ;;
        --pitch0-deg) pitch0="$2" ;;
        --width) width="$2" ;;
        --threads) threads="$2" ;;
        --timeout) timeout_s="$2" ;;
      esac
      shift
      ;;
    *) echo "$usage" >&2; exit 2 ;;
  esac
  shift
done
[[ -n "$plumb" ]] || plumb="$build/app/plumb"
[[ -n "$work" ]] || work="$build/eval-load"
[[ -x "$plumb" ]] || { echo "load.sh: $plumb missing: ninja -C $build plumb" >&2; exit 1; }
[[ -x /usr/bin/time ]] || { echo "load.sh: /usr/bin/time missing: apt-get install time" >&2; exit 1; }
command -v jq >/dev/null || { echo "load.sh: jq missing: apt-get install jq" >&2; exit 1; }

# Rows 30 deg apart in pitch: 50 deg views (38.6 deg vertically at 4:3) overlap by about 20%.
set_dir="$work/set"
stamp="$source $rows $views $size $fov $pitch0"
if [[ ! -f "$set_dir/.params" || "$(cat "$set_dir/.params")" != "$stamp" ]]; then
  rm -rf "$set_dir"
  mkdir -p "$set_dir/images" "$set_dir/truth"
  step=$(awk -v n="$views" 'BEGIN { printf "%.6f", 360.0 / n }')
  for ((r = 0; r < rows; ++r)); do
    pitch=$(awk -v r="$r" -v n="$rows" -v p="$pitch0" \
      'BEGIN { printf "%.3f", p + (r - (n - 1) / 2.0) * 30.0 }')
    row_dir="$work/row_$r"
    rm -rf "$row_dir"
    # Each row starts at its own yaw so that rows do not share view directions exactly.
    "$plumb" synth "$source" "$row_dir" --views "$views" --step-deg "$step" \
      --yaw0-deg "$(awk -v r="$r" -v s="$step" 'BEGIN { printf "%.6f", r * s / 3 }')" \
      --fov-deg "$fov" --size "$size" --pitch0-deg "$pitch" --pitch-deg 2 --roll-deg 3 \
      --seed $((101 + r)) --quality 90 >/dev/null
    for image in "$row_dir"/view_*.jpg; do
      name="$(basename "$image" .jpg)"
      mv "$image" "$set_dir/images/row${r}_$name.jpg"
      mv "$row_dir/$name.json" "$set_dir/images/row${r}_$name.json"
    done
    mv "$row_dir/ground_truth.json" "$set_dir/truth/row_$r.json"
    rm -rf "$row_dir"
  done
  echo "$stamp" >"$set_dir/.params"
fi

run_dir="$work/run"
rm -rf "$run_dir"
mkdir -p "$run_dir"
status=0
limit=()
[[ $timeout_s -eq 0 ]] || limit=(timeout "$timeout_s")
/usr/bin/time -v -o "$run_dir/time.txt" "${limit[@]}" "$plumb" stitch "$set_dir/images" \
  -o "$run_dir/pano.jpg" --report "$run_dir/report.json" --width "$width" \
  --threads "$threads" >"$run_dir/stdout.txt" 2>"$run_dir/stderr.txt" || status=$?

images=$(find "$set_dir/images" -name '*.jpg' | wc -l)
wall=$(awk -F': ' '/Elapsed \(wall clock\)/ { n = split($2, t, ":"); s = 0;
  for (i = 1; i <= n; ++i) s = s * 60 + t[i]; printf "%.1f", s }' "$run_dir/time.txt")
peak_mb=$(awk -F': ' '/Maximum resident set size/ { printf "%.0f", $2 / 1024 }' "$run_dir/time.txt")
registered=0
panoramas=0
stages=()
keys=(load features match pairwise bundle compose total)
if [[ -f "$run_dir/report.json" ]]; then
  registered=$(jq '[.panoramas[].images | length] | add // 0' "$run_dir/report.json")
  panoramas=$(jq '.panoramas | length' "$run_dir/report.json")
  for key in "${keys[@]}"; do
    stages+=("$(jq -r --arg k "$key" '.timings_s[$k] // 0 | . * 10 | round / 10' \
      "$run_dir/report.json")")
  done
else
  for key in "${keys[@]}"; do stages+=("-"); done
fi

header="| images | registered | panoramas | wall s |"
rule="|---:|---:|---:|---:|"
line="| $images | $registered | $panoramas | $wall |"
for k in "${!keys[@]}"; do
  header+=" ${keys[$k]} s |"
  rule+="---:|"
  line+=" ${stages[$k]} |"
done
header+=" peak RSS MB | target MB |"
rule+="---:|---:|"
line+=" $peak_mb | < $limit_mb |"
printf '%s\n%s\n%s\n' "$header" "$rule" "$line"

[[ $keep -eq 1 ]] || rm -f "$run_dir/pano.jpg"
if [[ $status -ne 0 ]]; then
  [[ $status -ne 124 ]] || echo "load.sh: plumb stitch timed out after $timeout_s s" >&2
  echo "load.sh: plumb stitch exited with $status:" >&2
  tail -n 20 "$run_dir/stderr.txt" >&2
  exit 1
fi
if [[ $peak_mb -ge $limit_mb ]]; then
  echo "load.sh: peak RSS $peak_mb MB exceeds $limit_mb MB" >&2
  exit 1
fi
