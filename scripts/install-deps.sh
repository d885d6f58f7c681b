#!/usr/bin/env bash
# Install every Debian package lamina's build, tests and plots need.
# libopenblas0-serial replaces the reference BLAS behind libblas.so.3 (Debian alternatives): the CHOLMOD
# supernodal factorisations of S and G run at OpenBLAS speed (docs/facsi.md "Cholesky block solves").
# Idempotent and non-interactive; run as root (or through sudo).
# --figures also installs ParaView's pvpython and Xvfb for the 3D views of scripts/figures.py (about 400 MB,
# so it is not part of the default install; docs/cases.md "Figures").
# Trilinos is linked through its trilinos_* libraries directly (see CMakeLists.txt),
# so the extra -dev packages its CMake config would demand are not needed.
set -euo pipefail
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO=sudo; fi
PKGS=(
  build-essential cmake pkg-config procps
  openmpi-bin libopenmpi-dev
  libtrilinos-teuchos-dev libtrilinos-epetra-dev libtrilinos-epetraext-dev
  libtrilinos-aztecoo-dev libtrilinos-ml-dev libtrilinos-amesos-dev libtrilinos-ifpack-dev
  libtrilinos-triutils-dev libtrilinos-galeri-dev libtrilinos-zoltan-dev libtrilinos-isorropia-dev
  libmetis-dev libhdf5-openmpi-dev libsuitesparse-dev libinih-dev libhypre-dev
  libblas-dev liblapack-dev libopenblas0-serial
  gmsh python3 python3-numpy python3-h5py python3-meshio python3-matplotlib
)
for arg in "$@"; do
  case "$arg" in
    --figures) PKGS+=(paraview python3-paraview xvfb xauth) ;;
    *) echo "install-deps: unknown option '$arg' (allowed: --figures)" >&2; exit 2 ;;
  esac
done
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PKGS[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
