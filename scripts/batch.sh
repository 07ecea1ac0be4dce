#!/usr/bin/env bash
# Stitches many folders in parallel: one panorama, report.json and log per folder, and a summary
# CSV. A failing folder does not stop the others. Run with --help for the options.
set -uo pipefail

usage() {
  cat <<'USAGE'
usage: scripts/batch.sh [options] DIR... [-- PLUMB_STITCH_OPTIONS...]

Runs `plumb stitch DIR -o pano.jpg --report report.json` for every DIR, several at once (GNU
parallel when installed, else xargs -P), and writes a summary CSV with one row per folder:

  folder,images,registered,time_s,status,exit_code

  images      image files in the folder (.jpg .jpeg .png .tif .tiff .exr .heic .heif)
  registered  images placed in a panorama (from report.json; 0 without a report)
  time_s      wall time of the stitch [s]
  status      ok, or failed (see the folder's log)
  exit_code   plumb's: 0 success, 1 stitching failed, 2 bad usage or configuration, 3 input errors

A failing folder does not stop the others; batch.sh exits 1 when any folder failed, else 0.

options:
  --out DIR        put each folder's results in DIR/NAME/ (NAME: the folder's name, made unique)
                   instead of DIR_IN/plumb-out/ inside each input folder
  --jobs N         folders stitched at once (default: the number of cores); each stitch gets
                   --threads max(1, cores / N)
  --summary FILE   the CSV (default: OUT/summary.csv with --out, else ./batch_summary.csv)
  --format EXT     panorama format: jpg (default), png, tif or exr
  --force          replace existing results
  --plumb PATH     the plumb binary (default: $PLUMB, else plumb on PATH, else build-release/ or
                   build/ of this checkout)
  -h, --help       this text
Everything after `--` goes to `plumb stitch` as is (e.g. -- --width 4000 --crop).

Each result folder holds pano.EXT, report.json and log.txt (plumb's stdout and stderr).
USAGE
}

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
self="$root/scripts/batch.sh"

# One folder: `batch.sh __one INDEX FOLDER` (called by xargs or parallel), configured through the
# exported BATCH_* variables; writes its CSV row to $BATCH_ROWS/INDEX.
if [[ "${1:-}" == "__one" ]]; then
  index="$2"
  folder="$3"
  result="$(sed -n "$((index + 1))p" "$BATCH_ROWS/results")"
  mkdir -p "$result"
  log="$result/log.txt"
  force=()
  [[ "$BATCH_FORCE" == 1 ]] && force=(--force)
  read -r -a extra <<<"$BATCH_EXTRA"
  images=0
  shopt -s nullglob nocaseglob
  for f in "$folder"/*.{jpg,jpeg,png,tif,tiff,exr,heic,heif}; do
    [[ -f "$f" ]] && images=$((images + 1))
  done
  start=$(date +%s.%N)
  "$BATCH_PLUMB" stitch "$folder" -o "$result/pano.$BATCH_FORMAT" --report "$result/report.json" \
    --threads "$BATCH_THREADS" "${force[@]}" "${extra[@]}" >"$log" 2>&1 </dev/null
  code=$?
  end=$(date +%s.%N)
  registered=0
  if [[ -f "$result/report.json" ]]; then
    registered=$(python3 -c 'import json, sys
print(sum(len(p["images"]) for p in json.load(open(sys.argv[1]))["panoramas"]))' \
      "$result/report.json" 2>/dev/null || echo 0)
  fi
  status=ok
  [[ $code -ne 0 ]] && status=failed
  csv_folder="$folder"
  if [[ "$csv_folder" == *[,\"]* ]]; then csv_folder="\"${csv_folder//\"/\"\"}\""; fi
  time_s=$(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.2f", b - a }')
  echo "$csv_folder,$images,$registered,$time_s,$status,$code" >"$BATCH_ROWS/$index"
  printf '%-7s %s (%s s, exit %s)\n' "$status" "$folder" "$time_s" "$code" >&2
  exit 0 # The row says how it went; xargs must not stop.
fi

cores=$(nproc 2>/dev/null || echo 1)
jobs="$cores"
out=""
summary=""
format=jpg
force=0
plumb="${PLUMB:-}"
folders=()
extra=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    -h | --help)
      usage
      exit 0
      ;;
    --out) out="${2:?--out needs a folder}"; shift 2 ;;
    --jobs) jobs="${2:?--jobs needs a number}"; shift 2 ;;
    --summary) summary="${2:?--summary needs a file}"; shift 2 ;;
    --format) format="${2:?--format needs jpg, png, tif or exr}"; shift 2 ;;
    --force) force=1; shift ;;
    --plumb) plumb="${2:?--plumb needs a path}"; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    -*) echo "batch.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) folders+=("$1"); shift ;;
  esac
done
if [[ ${#folders[@]} -eq 0 ]]; then
  echo "batch.sh: no folders given (see --help)" >&2
  exit 2
fi
if ! [[ "$jobs" =~ ^[1-9][0-9]*$ ]]; then
  echo "batch.sh: --jobs must be a positive number, got '$jobs'" >&2
  exit 2
fi
case "$format" in jpg | png | tif | exr) ;; *)
  echo "batch.sh: --format must be jpg, png, tif or exr, got '$format'" >&2
  exit 2
  ;;
esac
if [[ -z "$plumb" ]]; then
  for candidate in "$(command -v plumb 2>/dev/null)" "$root/build-release/app/plumb" \
    "$root/build/app/plumb"; do
    if [[ -n "$candidate" && -x "$candidate" ]]; then
      plumb="$candidate"
      break
    fi
  done
fi
if [[ -z "$plumb" || ! -x "$plumb" ]]; then
  echo "batch.sh: plumb not found: build it (scripts/demo.sh) or give --plumb PATH" >&2
  exit 2
fi
[[ -n "$out" ]] && mkdir -p "$out"
[[ -z "$summary" ]] && summary="${out:+$out/summary.csv}"
[[ -z "$summary" ]] && summary="batch_summary.csv"

rows="$(mktemp -d)"
trap 'rm -rf "$rows"' EXIT
# Each folder's result folder, one per line, in order (names made unique under --out).
declare -A taken=()
for folder in "${folders[@]}"; do
  if [[ -n "$out" ]]; then
    name="$(basename "$(realpath -m "$folder")")"
    unique="$name"
    k=2
    while [[ -n "${taken[$unique]:-}" ]]; do
      unique="$name-$k"
      k=$((k + 1))
    done
    taken[$unique]=1
    echo "$out/$unique"
  else
    echo "$folder/plumb-out"
  fi
done >"$rows/results"

export BATCH_PLUMB="$plumb" BATCH_ROWS="$rows" BATCH_FORMAT="$format" BATCH_FORCE="$force"
export BATCH_EXTRA="${extra[*]:-}"
threads=$((cores / jobs))
export BATCH_THREADS=$((threads > 0 ? threads : 1))

echo "batch.sh: ${#folders[@]} folders, $jobs at a time, $BATCH_THREADS threads each" >&2
for k in "${!folders[@]}"; do printf '%s\0%s\0' "$k" "${folders[$k]}"; done >"$rows/args"
if parallel --version 2>/dev/null | grep -q "GNU parallel"; then
  parallel --will-cite -0 -N2 -j "$jobs" "$self" __one {1} {2} <"$rows/args"
else
  xargs -0 -n 2 -P "$jobs" "$self" __one <"$rows/args"
fi

failed=0
{
  echo "folder,images,registered,time_s,status,exit_code"
  for k in "${!folders[@]}"; do
    if [[ -f "$rows/$k" ]]; then
      cat "$rows/$k"
      grep -q ',ok,0$' "$rows/$k" || failed=$((failed + 1))
    else
      echo "${folders[$k]},0,0,0,failed,-1"
      failed=$((failed + 1))
    fi
  done
} >"$summary"
echo "batch.sh: $((${#folders[@]} - failed)) ok, $failed failed; summary: $summary" >&2
[[ $failed -eq 0 ]]
