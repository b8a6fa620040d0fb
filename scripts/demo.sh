#!/usr/bin/env bash
# The main job end to end on the default task, the paper's SIG reach-avoid game:
#   1. solve the HJI value functions (sig_1v1 45^4 reach-avoid, sig_1v0 100^2 reach) and plot them;
#   2. train HJARL (PPO against the HJ attacker) and plain PPO, 1e7 steps each (the paper's budget);
#   3. evaluate both, and the optimal HJ defender as the reference, on the paper's 39x39 attacker lattice at
#      the three defender positions: capture maps and critic maps (PNG + JSON);
#   4. write results/demo/SUMMARY.md, a table of capture fractions and agreement with the HJ prediction.
# Resumable: solved value functions and finished training runs are reused (delete results/ to start over).
# Environment: DEMO_STEPS (default 10000000) trains for fewer steps, e.g. DEMO_STEPS=2000000 for a quick look.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/bootstrap.sh
BIN="${HJARL_BUILD_DIR:-build}/bin"
VF=results/value_functions
FIG=results/figures
DEMO=results/demo
STEPS="${DEMO_STEPS:-10000000}"
mkdir -p "$VF" "$FIG" "$DEMO"

echo "== 1. value functions" >&2
"$BIN/hjarl-solver" solve --config configs/sig_game.yaml --out "$VF"
for defender in "0.5,0.0" "0.0,0.0" "-0.5,-0.5"; do
  tag="${defender//,/_}"
  "$BIN/hjarl-solver" plot "$VF/sig_1v1" --dims 0,1 --slice "0,0,$defender" --out "$FIG/sig_1v1_defender_${tag}.png"
done
"$BIN/hjarl-solver" plot "$VF/sig_1v0" --dims 0,1 --out "$FIG/sig_1v0.png"

echo "== 2. training (${STEPS} steps each)" >&2
for run in sig_hjarl sig_ppo; do
  out="results/train/$run"
  if [ -f "$out/policy/manifest.json" ] && [ "$(cat "$out/.demo_budget" 2>/dev/null)" = "$STEPS" ]; then
    echo "$run: reusing $out (trained with the same budget)" >&2
    continue
  fi
  "$BIN/hjarl" train --config "configs/train/$run.yaml" --total-steps "$STEPS" --out "$out" --set run.overwrite=true
  echo "$STEPS" > "$out/.demo_budget"
done

echo "== 3. evaluation" >&2
for defender in "0.5,0" "0,0" "-0.5,-0.5"; do
  tag="${defender//,/_}"
  "$BIN/hjarl-eval" capture-map --hj-defender --defender="$defender" --attacker hj --value-functions "$VF" \
    --out "$DEMO/capture_hj_defender_$tag" > /dev/null
  for run in sig_hjarl sig_ppo; do
    "$BIN/hjarl-eval" capture-map --policy "results/train/$run/policy" --defender="$defender" --attacker hj \
      --value-functions "$VF" --out "$DEMO/capture_${run}_$tag" > /dev/null
    "$BIN/hjarl-eval" critic-map --policy "results/train/$run/policy" --defender="$defender" \
      --value-functions "$VF" --out "$DEMO/critic_${run}_$tag" > /dev/null
  done
done

echo "== 4. summary" >&2
python3 - "$DEMO" "$STEPS" <<'PY'
import json, sys, pathlib
demo, steps = pathlib.Path(sys.argv[1]), int(sys.argv[2])
rows = []
for name, label in [("hj_defender", "optimal HJ defender (reference)"), ("sig_hjarl", "HJARL"), ("sig_ppo", "PPO")]:
    cells = []
    for tag in ["0.5_0", "0_0", "-0.5_-0.5"]:
        c = json.loads((demo / f"capture_{name}_{tag}.json").read_text())
        cell = f"{c['capture_fraction']:.3f} / {c['agreement']['recall']:.3f}"
        critic = demo / f"critic_{name}_{tag}.json"
        if critic.exists():
            cell += f" / {json.loads(critic.read_text())['auc']:.3f}"
        cells.append(cell)
    rows.append(f"| {label} | " + " | ".join(cells) + " |")
paper = "| paper, HJARL (authors' numbers) | 0.959 | 0.832 | 0.615 |"
text = f"""# SIG reach-avoid game: capture maps against the HJ attacker

Training budget {steps:,} steps per method. Cells: capture fraction of the 1521 lattice starts / fraction
of the HJ defender-win starts captured (recall) / critic AUC against the HJ labels (learned policies).

| defender | (0.5, 0) | (0, 0) | (-0.5, -0.5) |
|---|---|---|---|
""" + "\n".join(rows) + "\n" + paper + """

Figures: capture_<method>_<defender>.png, critic_<method>_<defender>.png in this folder.
"""
(demo / "SUMMARY.md").write_text(text)
print(text)
PY
echo "demo: value functions in $VF, figures in $FIG, trained policies in results/train/, evaluation in $DEMO" >&2
