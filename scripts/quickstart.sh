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
echo "== assemble plan examples/beam"
./build/assemble plan examples/beam -o build/examples/beam-plan
echo
echo "Plan written to build/examples/beam-plan/plan.json; open the viewer:"
echo "  file://$(pwd)/build/examples/beam-plan/index.html"
echo "Check it independently with:  ./build/assemble verify build/examples/beam-plan/plan.json"
echo "Run the tests with:"
echo "  ctest --test-dir build --output-on-failure -j$(nproc)"
