#!/usr/bin/env bash
# First command of the README: installs what is missing (Debian 12), builds ferro in build/ and
# runs the built-in default case (spikes rising on a ferrofluid as a magnet approaches) so there is something to open in ParaView.
#   scripts/setup.sh            install, build, run
#   scripts/setup.sh --no-run   install and build only
# Idempotent: packages already installed are not touched, the build is incremental, and the run
# overwrites runs/default_spikes/.
set -euo pipefail

run_case=1
for arg in "$@"; do
  case $arg in
    --no-run) run_case=0 ;;
    -h | --help)
      sed -n '2,7p' "$0" | sed 's/^# \{0,1\}//'
      exit 0
      ;;
    *)
      echo "setup.sh: unknown argument '$arg' (try --help)" >&2
      exit 2
      ;;
  esac
done

cd "$(dirname "${BASH_SOURCE[0]}")/.."

# ---- System packages ----
# Installed with their recommends: that is the set the project was built and tested with
# (paraview-dev's VTK CMake config and pvbatch pull in several of them). python3-paraview
# (pvbatch's Python), mpi-default-bin (pvbatch is an MPI program) and xauth (xvfb-run) are
# named anyway. python3-matplotlib: scripts/accuracy_plot.py (`ferro bench accuracy`'s plot);
# ffmpeg: scripts/render.py --movie; mpi-default-dev: `mpirun -np N ferro run` (Open MPI).
packages=(build-essential cmake libeigen3-dev libhdf5-dev libtomlplusplus-dev libcli11-dev
  libgtest-dev paraview paraview-dev python3-paraview python3-matplotlib mpi-default-bin
  mpi-default-dev xvfb xauth git ffmpeg)
missing=()
for p in "${packages[@]}"; do
  if ! dpkg -s "$p" 2>/dev/null | grep -q '^Status: install ok installed'; then
    missing+=("$p")
  fi
done
if ((${#missing[@]})); then
  if ! command -v apt-get >/dev/null; then
    echo "setup.sh: missing packages ${missing[*]} and no apt-get (not Debian?): install them" >&2
    exit 1
  fi
  sudo=()
  if [[ $(id -u) -ne 0 ]]; then
    if ! command -v sudo >/dev/null; then
      echo "setup.sh: need root or sudo to install: ${missing[*]}" >&2
      exit 1
    fi
    sudo=(sudo)
  fi
  echo "setup.sh: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -q
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${missing[@]}"
else
  echo "setup.sh: all system packages present"
fi

# ---- Build ----
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$jobs"

if ((!run_case)); then
  echo "setup.sh: built build/ferro (--no-run: no case run)"
  exit 0
fi

# ---- First run: the embedded default case ----
build/ferro run --overwrite
out=runs/default_spikes
echo
echo "setup.sh: done. Output of the default case: $PWD/$out"
echo "Open it in ParaView with:"
echo "  paraview $out/particles.pvd"
