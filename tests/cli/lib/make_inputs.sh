# Sourced by the interop tests: small real outputs of the tools, made in the current folder.
#   make_sim BIN   -> sim.h5  (demsim: 200 spheres, E x 1e-3, 4 periods; frames with NaN observables)
#   make_exp BIN   -> exp.h5  (xct2centroids on the shipped sample scan: 300 beads, cylinder)
make_sim() {
  "$1/demsim" run --set particles.count=200 --set container.diameter=0.012 --set material.stiffness_scale=0.001 \
    --set vibration.periods=4 --set output.every_periods=2 --set relax.max_time=0.05 -q -o sim.h5
}
make_exp() {
  local src; src=$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)
  "$1/xct2centroids" "$src/sample_data/xct_scan.tif" -o exp.h5 -q > /dev/null
}
