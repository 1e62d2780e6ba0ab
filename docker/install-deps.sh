#!/usr/bin/env bash
# Installs every Debian 12 package volmesh needs to build and test (with --build: to build only). Idempotent:
# packages already present are skipped, and when nothing is missing apt is not touched at all (no network,
# seconds).
# Also what docker/Dockerfile runs, so the container and a bare machine are built the same way.
set -euo pipefail

packages=(
  # toolchain: ninja builds faster than make on 2 cores; ccache makes CI's repeated builds cheap
  cmake g++ ninja-build ccache pkg-config git ca-certificates
  # mesher: CGAL's 3-D (regular) triangulations, with GMP/MPFR for its exact predicates
  libcgal-dev libgmp-dev libmpfr-dev
  # image: ITK reads NRRD, NIfTI, MetaImage and DICOM (through GDCM) and has the filters we use
  libinsighttoolkit5-dev
  # GDCM's CMake export names its command-line tools; without them every configure prints pages of warnings
  libgdcm-tools
  # mesh_io: VTK writes and reads .vtu
  libvtk9-dev
  # oracle_vdb: OpenVDB sparse grids; its CMake find module needs TBB, Boost iostreams and Blosc
  libopenvdb-dev libtbb-dev libboost-iostreams-dev libboost-system-dev libblosc-dev
  # header-only helpers: linear algebra, command line, JSON reports
  libeigen3-dev libcli11-dev nlohmann-json3-dev
  # compressed inputs (.inr.gz, .nii.gz)
  zlib1g-dev
  # the Python module (pipelines/python): pybind11 and the Debian python3 it is built for, with numpy
  pybind11-dev python3-dev python3-numpy
)
test_packages=(
  # tests and benchmarks; python3 checks JSON output in the end-to-end tests
  libgtest-dev libgmock-dev libbenchmark-dev python3
  # the real readers and solvers the exported meshes are tested against: meshio, Gmsh (program and
  # python API), CalculiX (a linear static solve of the .inp), dolfinx (reads .msh, solves Poisson), VTK python
  python3-meshio gmsh python3-gmsh calculix-ccx python3-dolfinx python3-vtk9
  # front ends: the batch workflow runs on Snakemake 7; script(1) gives the progress-bar test a terminal;
  # strace shows which files the batch process itself opens (each input once)
  snakemake bsdutils strace
  # the SLURM test (tests/slurm.sh) starts its own one-node cluster: slurmctld, slurmd, the clients, munged
  slurm-wlm munge
  # the Python module's tests (pytest; NIfTI round trips with nibabel) and its examples (matplotlib)
  python3-pytest python3-nibabel python3-matplotlib
)

# --build: only what building volmesh needs (the container); default: also what the tests need.
if [ "${1:-}" != "--build" ]; then
  packages+=("${test_packages[@]}")
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q '^install ok installed$'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${#missing[@]} missing packages: ${missing[*]}"
if [ "$(id -u)" -ne 0 ]; then
  echo "install-deps: must run as root to install packages (try: sudo bash $0)" >&2
  exit 77
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
