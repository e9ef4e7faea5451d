#!/usr/bin/env bash
# The README's first command: installs the Debian packages, builds assemble (Release) into build/,
# and runs the main job on the bundled example. Safe to run again: everything is incremental.
# Set ASSEMBLE_WERROR=ON to fail on compiler warnings (CI does).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DASSEMBLE_WERROR="${ASSEMBLE_WERROR:-OFF}"
cmake --build build -j"$(nproc)"
echo
echo "== assemble inspect examples/beam"
./build/assemble inspect examples/beam --json build/examples/beam/inspect.json
echo
echo "Report written to build/examples/beam/inspect.json. Run the tests with:"
echo "  ctest --test-dir build --output-on-failure -j$(nproc)"
