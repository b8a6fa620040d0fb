#!/usr/bin/env bash
# The 7-game protocol of REFERENCE.md 2 against simulated TurtleBot3s: for each start state of
# configs/bridge/seven_games.csv, start hjarl-tb3-sim with the two robots there, play one game with
# hjarl-bridge, stop the simulator. Games go to OUT/games.jsonl (one line each), summaries to stdout, and the
# last line counts the captures.
#
#   robot_bridge/scripts/seven_games.sh BIN_DIR OUT_DIR [hjarl-bridge flags...]
#   e.g. ... build/bin /tmp/seven --attacker hj --value-function results/value_functions/dubins_1v0
#        ... build/bin /tmp/seven --defender results/runs/hjarl/policy --attacker hj --value-function ...
# Runs on an isolated domain (HJARL_SEVEN_GAMES_DOMAIN, default 77) so no real robot can hear it.
# HJARL_SEVEN_GAMES_SIM_FLAGS adds simulator flags, e.g. "--noise-xy 0.005 --noise-yaw 0.01 --latency 0.05";
# HJARL_SEVEN_GAMES_POSITIONS replaces the start file. `hjarl experiment reach-avoid-dubins --robots sim` runs this
# script once per defender (its --domain, --starts and --sim-flags set the three variables).
set -euo pipefail
if [[ $# -lt 2 ]]; then
  sed -n 2,13p "$0" >&2
  exit 2
fi
bin=$1
out=$2
shift 2
here=$(cd "$(dirname "$0")/../.." && pwd)
positions=${HJARL_SEVEN_GAMES_POSITIONS:-$here/configs/bridge/seven_games.csv}
domain=${HJARL_SEVEN_GAMES_DOMAIN:-77}
mkdir -p "$out"
: > "$out/games.jsonl"
sim_pid=
cleanup() { if [[ -n $sim_pid ]]; then kill -TERM "$sim_pid" 2>/dev/null || true; wait "$sim_pid" 2>/dev/null || true; fi; }
trap cleanup EXIT

captures=0
games=0
while IFS=, read -r game xa ya tha xd yd thd; do
  [[ $game =~ ^[0-9]+$ ]] || continue
  # shellcheck disable=SC2086  # the simulator flags are meant to split into words
  "$bin/hjarl-tb3-sim" --domain "$domain" --ns tb3_0 --pose "$xd,$yd,$thd" --ns tb3_1 --pose "$xa,$ya,$tha" \
    ${HJARL_SEVEN_GAMES_SIM_FLAGS:-} \
    > "$out/sim_$game.out" 2> "$out/sim_$game.err" &
  sim_pid=$!
  # The simulator prints its ready line once its endpoints exist.
  for _ in $(seq 100); do grep -q '"ready":true' "$out/sim_$game.out" 2>/dev/null && break; sleep 0.05; done
  set +e
  "$bin/hjarl-bridge" --domain "$domain" --defender-ns tb3_0 --attacker-ns tb3_1 --log "$out/games.jsonl" \
    --start-timeout 10 "$@" > "$out/bridge_$game.out" 2> "$out/bridge_$game.err"
  code=$?
  set -e
  cleanup
  sim_pid=
  summary=$(tail -n 1 "$out/bridge_$game.out")
  echo "$summary"
  games=$((games + 1))
  if [[ $code -ne 0 ]]; then echo "game $game: hjarl-bridge exited with $code (see $out/bridge_$game.err)" >&2; fi
  if [[ $summary == *'"outcome":"captured"'* ]]; then captures=$((captures + 1)); fi
done < "$positions"
echo "{\"games\": $games, \"captures\": $captures, \"log\": \"$out/games.jsonl\"}"
