#!/usr/bin/env bash
# Installs granxtal's build and run dependencies from Debian 12 packages (only the missing ones).
set -euo pipefail
PKGS=(build-essential cmake pkg-config
      libinsighttoolkit5-dev libeigen3-dev
      libhdf5-dev libssl-dev libboost-dev libopencv-dev libtiff-dev libcli11-dev nlohmann-json3-dev libtomlplusplus-dev
      libgtest-dev libgmock-dev libbenchmark-dev gnuplot-nox
      python3 python3-numpy python3-scipy python3-h5py python3-mdanalysis
      lammps python3-paraview
      snakemake slurm-wlm munge chromium)
# lammps: the independent cross-check of the order metrics and LAMMPS read_dump of our dumps;
# python3-paraview: VTK's readers and paraview.simple open our .vtp/.pvd; python3-mdanalysis opens
# our dumps and H5MD files (tests/cli/interop_*.sh); snakemake runs gx-study's workflow,
# slurm-wlm + munge the single-node Slurm of tests/cli/study_slurm.sh (tools/slurm_local.sh),
# chromium opens the study report in tests/cli/study_report_browser.sh. None may be missing:
# tools/test.sh fails on a skipped test.
# Reference tools of the benchmarks (bench/*.sh): `tools/install_deps.sh --bench`.
if [ "${1:-}" = "--bench" ]; then
  PKGS+=(voro++ liggghts python3-skimage linux-perf valgrind)
fi
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#PKGS[@]} packages present" >&2
  exit 0
fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install_deps: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
