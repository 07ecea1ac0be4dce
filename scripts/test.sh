#!/usr/bin/env bash
# Installs what is missing, builds plumb in Release with tests and runs every test with ctest; then
# builds it again with clang, AddressSanitizer and UBSan (build-sanitize/, which also holds the
# libFuzzer targets), runs the tests labelled `fast` there and each fuzz target for 60 s.
#   scripts/test.sh              what CI runs (.ci/run)
#   scripts/test.sh --sanitize   only the sanitizer build: the whole suite, then the fuzz runs
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

mode=default
case "${1:-}" in
  "") ;;
  --sanitize) mode=sanitize ;;
  *) echo "usage: scripts/test.sh [--sanitize]" >&2; exit 2 ;;
esac

"$root/scripts/setup.sh"
jobs="$(nproc)"

if [[ $mode == default ]]; then
  build="${PLUMB_BUILD_DIR:-$root/build}"
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DPLUMB_BUILD_TESTS=ON >/dev/null
  cmake --build "$build" --parallel "$jobs"
  ctest --test-dir "$build" --output-on-failure --parallel "$jobs" --timeout 900
fi

# The sanitizer build: -O1 keeps the instrumented tests fast enough, line tables name the lines in
# reports. Any report fails its test: ASan and (with -fno-sanitize-recover) UBSan exit non-zero,
# LeakSanitizer at exit.
sanitize="${PLUMB_SANITIZE_BUILD_DIR:-$root/build-sanitize}"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:halt_on_error=1:strict_string_checks=1:check_initialization_order=1:strict_init_order=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$root/fuzz/lsan.supp:print_suppressions=0}"
cmake -S "$root" -B "$sanitize" -G Ninja -DCMAKE_CXX_COMPILER=clang++-14 \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only" \
  -DPLUMB_BUILD_TESTS=ON -DPLUMB_FUZZ=ON >/dev/null
if [[ $mode == default ]]; then
  cmake --build "$sanitize" --parallel "$jobs" --target plumb_fast_tests plumb_fuzz
  ctest --test-dir "$sanitize" --output-on-failure --parallel "$jobs" --timeout 900 -L fast
else
  cmake --build "$sanitize" --parallel "$jobs"
  ctest --test-dir "$sanitize" --output-on-failure --parallel "$jobs" --timeout 1800 -LE fuzz
fi
# The fuzzers side by side, 60 s each (a wall-clock bound, so four at once take a minute).
ctest --test-dir "$sanitize" --output-on-failure --parallel 4 -L fuzz
