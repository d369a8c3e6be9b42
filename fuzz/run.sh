#!/usr/bin/env bash
# Runs every libFuzzer target of a fuzz build (fuzz/CMakeLists.txt) for SECONDS each on its
# seed corpus; exits non-zero on the first finding (the crashing input is left in the build
# directory as crash-*/leak-*/timeout-*). docs/reliability.md "Fuzzing".
#   fuzz/run.sh BUILD_DIR SECONDS [TARGET...]
set -euo pipefail
build=${1:?usage: fuzz/run.sh BUILD_DIR SECONDS [TARGET...]}
seconds=${2:?usage: fuzz/run.sh BUILD_DIR SECONDS [TARGET...]}
shift 2
build=$(cd "$build" && pwd)
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(event_line dataset samples_csv ranging_model scenario_yaml method_config locate follow)
fi
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
for target in "${targets[@]}"; do
  exe="$build/fuzz/tagnav_fuzz_$target"
  corpus="$build/fuzz/corpus/$target"
  work="$build/fuzz/work/$target"
  mkdir -p "$work"
  # A dictionary of the target's keywords, when fuzz/TARGET.dict exists.
  dict=()
  source_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
  if [ -f "$source_dir/$target.dict" ]; then dict=("-dict=$source_dir/$target.dict"); fi
  echo "--- fuzz $target for ${seconds}s"
  # The seed corpus stays read-only; new inputs go to the work directory (first corpus dir).
  "$exe" "${dict[@]}" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
      -artifact_prefix="$build/fuzz/" -print_final_stats=1 "$work" "$corpus" 2>&1 |
      grep -E "^(Done |stat::average_exec_per_sec|==[0-9]+==ERROR|SUMMARY)" || true
  # libFuzzer's exit status is lost in the pipe: a finding leaves an artifact behind.
  if ls "$build/fuzz"/crash-* "$build/fuzz"/leak-* "$build/fuzz"/timeout-* >/dev/null 2>&1; then
    echo "fuzz: $target found a problem (artifacts in $build/fuzz)" >&2
    exit 1
  fi
done
