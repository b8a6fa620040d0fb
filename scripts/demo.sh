#!/usr/bin/env bash
# The main job end to end on the default task (the SIG reach-avoid game): bootstrap, solve the value
# functions, write their figures. Later stages (training, evaluation) extend this script.
# Output: results/value_functions/*.npy|json (loadable with numpy) and results/figures/*.png.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/bootstrap.sh
BIN="${HJARL_BUILD_DIR:-build}/bin"
OUT=results/value_functions
FIG=results/figures
mkdir -p "$OUT" "$FIG"

"$BIN/hjarl-solver" solve --config configs/sig_game.yaml --out "$OUT"

# The 1v1 value over attacker positions for the paper's defender positions, and the 1v0 reach value.
for defender in "0.5,0.0" "0.0,0.0" "-0.5,-0.5"; do
  tag="${defender//,/_}"
  "$BIN/hjarl-solver" plot "$OUT/sig_1v1" --dims 0,1 --slice "0,0,$defender" --out "$FIG/sig_1v1_defender_${tag}.png"
done
"$BIN/hjarl-solver" plot "$OUT/sig_1v0" --dims 0,1 --out "$FIG/sig_1v0.png"
"$BIN/hjarl-solver" query "$OUT/sig_1v1" --state 0.0,0.0,0.5,0.0 --inputs
echo "demo: value functions in $OUT, figures in $FIG"
