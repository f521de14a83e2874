#!/usr/bin/env bash
# Installs the Debian 12 packages tetcast needs; does nothing when they are all there.
set -euo pipefail
PKGS=(
  build-essential cmake ninja-build pkg-config
  libtet1.5-dev tetgen                      # TetGen: surface -> tets
  libopenvdb-dev libboost-iostreams-dev     # OpenVDB volumes (iostreams is a hidden dependency)
  libopenmesh-dev                           # OFF/OBJ/PLY/STL surfaces
  libopenexr-dev libimath-dev               # float EXR output
  libtbb-dev                                # threads
  libpugixml-dev zlib1g-dev                 # .vtu XML and compression
  libdeflate-dev                            # .vtu zlib blocks inflated faster (optional)
  nlohmann-json3-dev libcli11-dev           # scenes / --json, the command line
  libcerf-dev libboost-dev libpng-dev       # erfcx and Dawson, exact predicates, PNG preview
  libgtest-dev libbenchmark-dev             # tests, micro-benchmarks
  pybind11-dev python3-dev python3-numpy python3-pytest python3-openvdb   # Python module
  python3-matplotlib python3-mpmath         # benchmark plots, quadrature error tables
  libcgal-demo                              # CGAL's data set: the real surfaces of the tests
  python3-vtk9                              # VTK's writers make test files; VTK opens our .pvtu
  qemu-user                                 # tests: the tool on CPUs without AVX2 / AVX-512
  libsimde-dev                              # the SSE level runs the AVX2 kernels on SSE4.2
  libopenmpi-dev openmpi-bin                # distributed render (tetcast::mpi), mpirun
  clang-14 libclang-rt-14-dev               # scripts/fuzz.sh: clang and libFuzzer's runtime
)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PKGS[@]} packages present"
  exit 0
fi
echo "setup: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
