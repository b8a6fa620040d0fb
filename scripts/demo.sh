#!/usr/bin/env bash
# The main job end to end on the default task, the paper's SIG reach-avoid game:
#   1. solve the HJI value functions (sig_1v1 45^4 reach-avoid, sig_1v0 100^2 reach) and plot them;
#   2. `hjarl experiment reach-avoid-sig`: train HJARL, PPO, RARL and RAP with the paper's settings and
#      budget (1e7 steps each), play each (and the optimal HJ defender, the reference) from the paper's 39x39
#      attacker lattice at the three defender positions against the HJ attacker, map their critics against the
#      HJ value, and write results/reach-avoid-sig/REPORT.md (table beside the authors' numbers, acceptance,
#      grid figures capture_maps.png and critic_maps.png, experiment.json with config, seeds, revision, timings).
# Resumable: solved value functions and finished training runs are reused (delete results/ to start over).
# Environment: DEMO_STEPS (default 10000000) trains for fewer steps, e.g. DEMO_STEPS=2000000 for a quick look;
# DEMO_METHODS (default hjarl,ppo,rarl,rap).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/bootstrap.sh
BIN="${HJARL_BUILD_DIR:-build}/bin"
VF=results/value_functions
FIG=results/figures
mkdir -p "$VF" "$FIG"

echo "== 1. value functions" >&2
"$BIN/hjarl-solver" solve --config configs/sig_game.yaml --out "$VF"
for defender in "0.5,0.0" "0.0,0.0" "-0.5,-0.5"; do
  tag="${defender//,/_}"
  "$BIN/hjarl-solver" plot "$VF/sig_1v1" --dims 0,1 --slice "0,0,$defender" --out "$FIG/sig_1v1_defender_${tag}.png"
done
"$BIN/hjarl-solver" plot "$VF/sig_1v0" --dims 0,1 --out "$FIG/sig_1v0.png"

echo "== 2. train, evaluate, report" >&2
"$BIN/hjarl" experiment reach-avoid-sig --steps "${DEMO_STEPS:-10000000}" --methods "${DEMO_METHODS:-hjarl,ppo,rarl,rap}" \
  --value-functions "$VF" --out results/reach-avoid-sig
sed -n '/^## Results/,/^## Figures/p' results/reach-avoid-sig/REPORT.md
echo "demo: value functions in $VF, figures in $FIG, report in results/reach-avoid-sig/REPORT.md" >&2
