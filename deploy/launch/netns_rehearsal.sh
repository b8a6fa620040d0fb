#!/usr/bin/env bash
# A multi-machine training run rehearsed on one machine: two network namespaces ("hosts") joined by a veth
# pair, the discovery server and the learner on host A (10.77.0.1), the workers on host B (10.77.0.2), UDP
# only and no multicast between them: what crosses the "network" is exactly what would cross a real one.
# Needs root (ip netns). Pendulum, a few updates; exits 0 when the learner finished all of them.
#   deploy/launch/netns_rehearsal.sh [CONFIG] [--workers N]
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN="${HJARL_BIN:-build/bin}"
config="${1:-configs/train/pendulum_ppo.yaml}"
workers=2
[ "${2:-}" = "--workers" ] && workers="$3"
[ "$(id -u)" -eq 0 ] || { echo "netns_rehearsal.sh: needs root (ip netns)" >&2; exit 2; }
out="$(mktemp -d /tmp/hjarl-netns.XXXXXX)"
a=hjarl-a-$$; b=hjarl-b-$$
cleanup() {
  for ns in "$a" "$b"; do
    for p in $(ip netns pids "$ns" 2>/dev/null); do kill -9 "$p" 2>/dev/null || true; done
    ip netns del "$ns" 2>/dev/null || true
  done
}
trap cleanup EXIT
ip netns add "$a"; ip netns add "$b"
ip link add "veth-$$-a" type veth peer name "veth-$$-b"
ip link set "veth-$$-a" netns "$a"; ip link set "veth-$$-b" netns "$b"
ip -n "$a" addr add 10.77.0.1/24 dev "veth-$$-a"; ip -n "$b" addr add 10.77.0.2/24 dev "veth-$$-b"
for ns in "$a" "$b"; do ip -n "$ns" link set lo up; done
ip -n "$a" link set "veth-$$-a" up; ip -n "$b" link set "veth-$$-b" up
# No ping on minimal machines: the veth is up once both ends have their addresses.

sets=(--set "run.workers=$workers" --set "rollout.num_envs=$workers" --set rollout.num_steps=512
      --set "run.total_steps=$((workers * 512 * 8))" --set evaluation.episodes=0 --set "run.output_dir=$out")
ip netns exec "$a" fast-discovery-server -i 0 -l 10.77.0.1 -p 11811 > "$out/server.log" 2>&1 &
sleep 0.5
export ROS_DISCOVERY_SERVER=10.77.0.1:11811
ip netns exec "$a" "$BIN/hjarl-learner" --config "$config" "${sets[@]}" --transport udp > "$out/learner.log" 2>&1 &
learner=$!
for ((k = 0; k < workers; k++)); do
  ip netns exec "$b" "$BIN/hjarl-worker" --config "$config" --index "$k" "${sets[@]}" --transport udp \
    > "$out/worker-$k.log" 2>&1 &
done
start=$(date +%s)
if timeout 120 tail --pid="$learner" -f /dev/null; then :; fi
wait "$learner"; status=$?
updates=$(wc -l < "$out/stats.jsonl" 2>/dev/null || echo 0)
echo "netns rehearsal: learner exit $status, $updates updates in $(( $(date +%s) - start )) s; logs in $out"
[ "$status" -eq 0 ] && [ "$updates" -eq 8 ]
