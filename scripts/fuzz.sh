#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for SECONDS (default 30) on
# a scratch copy of its seed corpus in fuzz/corpus/, which is never grown.
#
#   scripts/fuzz.sh [SECONDS]
#
# Exits non-zero when a fuzzer finds a crash, sanitizer report, leak, timeout or out-of-memory;
# the reproducing inputs are kept in $FUZZ_FINDINGS (default /tmp/fuzz-findings). Reproduce one
# with: build-fuzz/fuzz/fuzz_mesh_reader /tmp/fuzz-findings/fuzz_mesh_reader-crash-...
# Environment: FUZZ_BUILD_DIR (default build-fuzz), FUZZ_FINDINGS, FUZZ_JOBS (build jobs, 2).
set -euo pipefail

seconds="${1:-30}"
if ! [[ "${seconds}" =~ ^[0-9]+$ ]] || ((seconds < 1)); then
  echo "usage: $0 [SECONDS]  (whole seconds per fuzzer, default 30)" >&2
  exit 2
fi
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${FUZZ_BUILD_DIR:-${root}/build-fuzz}"
findings="${FUZZ_FINDINGS:-/tmp/fuzz-findings}"
jobs="${FUZZ_JOBS:-2}"
targets=(fuzz_mesh_reader fuzz_manifest)

if [[ -f "${build}/CMakeCache.txt" ]] &&
  ! grep -q '^CMAKE_CXX_COMPILER:.*clang' "${build}/CMakeCache.txt"; then
  echo "error: ${build} was configured with another compiler than clang; remove it first" >&2
  exit 2
fi
CC=clang CXX=clang++ cmake -S "${root}" -B "${build}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DASSEMBLE_BUILD_FUZZ=ON -DASSEMBLE_BUILD_TESTS=OFF -DASSEMBLE_BUILD_BENCH=OFF \
  -DASSEMBLE_WERROR=OFF >/dev/null
cmake --build "${build}" -j"${jobs}" --target "${targets[@]}"

scratch="$(mktemp -d "${TMPDIR:-/tmp}/assemble-fuzz-run.XXXXXX")"
trap 'rm -rf "${scratch}"' EXIT
mkdir -p "${findings}"

declare -A corpus=([fuzz_mesh_reader]=mesh [fuzz_manifest]=manifest)
status=0
for target in "${targets[@]}"; do
  kind="${corpus[${target}]}"
  mkdir -p "${scratch}/${target}/corpus" "${scratch}/${target}/tmp"
  cp "${root}/fuzz/corpus/${kind}/"* "${scratch}/${target}/corpus/"
  log="${scratch}/${target}/log.txt"
  echo "== ${target}: ${seconds} s"
  # The harness's temporary files go to the scratch folder, so a crash leaves nothing behind.
  set +e
  TMPDIR="${scratch}/${target}/tmp" \
    ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:${ASAN_OPTIONS:-}" \
    UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:${UBSAN_OPTIONS:-}" \
    "${build}/fuzz/${target}" -max_total_time="${seconds}" -rss_limit_mb=2048 -timeout=30 \
    -max_len=8192 -dict="${root}/fuzz/dict/${kind}.dict" -print_final_stats=1 \
    -artifact_prefix="${findings}/${target}-" "${scratch}/${target}/corpus" >"${log}" 2>&1
  rc=$?
  set -e
  if ((rc == 0)); then
    grep -E '^(#[0-9]+[[:space:]]+DONE|stat::number_of_executed_units|stat::peak_rss_mb)' "${log}" ||
      tail -n 3 "${log}"
    echo "   corpus: $(ls "${scratch}/${target}/corpus" | wc -l) inputs (scratch copy)"
  else
    status=1
    echo "!! ${target} found a problem (exit ${rc}); log tail:"
    tail -n 60 "${log}"
    cp "${log}" "${findings}/${target}-log.txt"
    echo "!! reproducer(s) and log in ${findings}:"
    ls -1 "${findings}" | grep "^${target}-" || true
  fi
done
exit "${status}"
