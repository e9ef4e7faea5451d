#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for SECONDS (default 30) on
# a scratch copy of its seed corpus in fuzz/corpus/, which is never grown.
#
#   scripts/fuzz.sh [SECONDS]
#
# Exits non-zero when a fuzzer finds a crash, sanitizer report, leak (third-party leaks listed in
# fuzz/lsan.supp aside), timeout (one input over 10 s) or out-of-memory (over 2 GB); the inputs
# that reproduce them and the fuzzer's log are copied to $FUZZ_FINDINGS (default
# /tmp/fuzz-findings). Reproduce one with
#   build-fuzz/fuzz/fuzz_mesh_reader /tmp/fuzz-findings/fuzz_mesh_reader-crash-...
# Environment:
#   FUZZ_KEEP_GOING=1  keep fuzzing after a finding (libFuzzer -fork=1 -ignore_crashes=1 ...), to
#                      collect several findings in one run; the exit status still reports them
#   FUZZ_BUILD_DIR (default build-fuzz), FUZZ_FINDINGS, FUZZ_JOBS (build jobs, default 2)
#   FUZZ_RUNS=N (and FUZZ_SEED, default 1): a reproducible run of N inputs per fuzzer with a fixed
#                      seed instead of a timed one (SECONDS still caps it). CI uses this, so that a
#                      run that passed once passes again on the same code.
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
repro_flags=()
if [[ -n "${FUZZ_RUNS:-}" ]]; then repro_flags=(-runs="${FUZZ_RUNS}" -seed="${FUZZ_SEED:-1}"); fi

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

declare -A corpus=([fuzz_mesh_reader]=mesh [fuzz_manifest]=manifest)
mode_flags=()
if [[ "${FUZZ_KEEP_GOING:-0}" == 1 ]]; then
  mode_flags=(-fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1)
fi
status=0
for target in "${targets[@]}"; do
  kind="${corpus[${target}]}"
  work="${scratch}/${target}"
  mkdir -p "${work}/corpus" "${work}/tmp" "${work}/artifacts"
  cp "${root}/fuzz/corpus/${kind}/"* "${work}/corpus/"
  log="${work}/log.txt"
  echo "== ${target}: ${seconds} s"
  # TMPDIR: the harness's temporary files go to the scratch folder, so a crash leaves nothing.
  set +e
  TMPDIR="${work}/tmp" \
    ASAN_OPTIONS="detect_leaks=1:${ASAN_OPTIONS:-}" \
    LSAN_OPTIONS="suppressions=${root}/fuzz/lsan.supp:print_suppressions=0:${LSAN_OPTIONS:-}" \
    UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:${UBSAN_OPTIONS:-}" \
    "${build}/fuzz/${target}" -max_total_time="${seconds}" "${repro_flags[@]}" \
    -rss_limit_mb=2048 -timeout=10 \
    -max_len=8192 -dict="${root}/fuzz/dict/${kind}.dict" -print_final_stats=1 \
    -artifact_prefix="${work}/artifacts/${target}-" "${mode_flags[@]}" "${work}/corpus" \
    >"${log}" 2>&1
  rc=$?
  set -e
  found=("${work}/artifacts/"*)
  [[ -e "${found[0]}" ]] || found=()
  if ((rc == 0 && ${#found[@]} == 0)); then
    summary="$(grep -aoE '#[0-9]+[[:space:]]+DONE .*|#[0-9]+: cov: .*' "${log}" | tail -n 1 || true)"
    echo "   ${summary:-$(tail -n 1 "${log}")}"
    grep -aE '^stat::(number_of_executed_units|peak_rss_mb)' "${log}" | sed 's/^/   /' || true
    echo "   corpus: $(find "${work}/corpus" -type f | wc -l) inputs (scratch copy, discarded)"
  else
    status=1
    echo "!! ${target} found ${#found[@]} problem input(s) (libFuzzer exit ${rc}); log tail:"
    tail -n 60 "${log}"
    mkdir -p "${findings}"
    cp "${log}" "${findings}/${target}-log.txt"
    ((${#found[@]} == 0)) || cp "${found[@]}" "${findings}/"
    echo "!! reproducers and log copied to ${findings}:"
    for f in "${found[@]}"; do echo "   ${findings}/$(basename "${f}")"; done
  fi
done
exit "${status}"
