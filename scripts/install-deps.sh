#!/usr/bin/env bash
# Installs every Debian 12 package assemble needs to build, test and benchmark. Idempotent: run it
# as root (or with sudo) as often as you like; packages already present are left alone.
set -euo pipefail

packages=(
  build-essential cmake ninja-build ccache pkg-config git
  clang libclang-rt-14-dev            # libFuzzer targets (scripts/fuzz.sh)
  libeigen3-dev libfmt-dev libspdlog-dev libcli11-dev nlohmann-json3-dev libtbb-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libfcl-dev libccd-dev               # collision and distance (BVH of OBBRSS)
  libassimp-dev libtinyobjloader-dev  # mesh readers
  libqhull-dev                        # convex hulls, Ferrari–Canny wrench hulls
  libboost-dev                        # header-only Boost.Geometry (2-D hulls for the ε bound)
  libnlopt-cxx-dev                    # SLSQP for push forces (pulls libnlopt-dev: NLopt::nlopt)
  libopenvdb-dev libboost-iostreams-dev  # signed distance fields (OpenVDB's Find module needs Boost.Iostreams)
  libmeshoptimizer-dev                # simplifies finely tessellated meshes before voxelising
  libompl-dev libboost-serialization-dev libboost-filesystem-dev libboost-system-dev  # motion planning (OMPL_LIBRARIES names these Boost libraries)
  libjs-three                         # three.js r111, copied next to the plan viewer page
  libocct-foundation-dev libocct-modeling-data-dev libocct-modeling-algorithms-dev
  libocct-data-exchange-dev           # OpenCASCADE: CAD solids for `assemble generate`
  libhdf5-dev                         # dataset shards
  libopenmpi-dev openmpi-bin          # `mpirun -n K assemble dataset`
  libtorch-dev libopenblas0-pthread libtcmalloc-minimal4  # PAST (CPU libtorch; OpenBLAS and tcmalloc make it 20x faster)
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages already installed"
  exit 0
fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-deps: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install-deps: done"
