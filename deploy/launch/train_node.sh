#!/usr/bin/env bash
# One machine's share of a multi-machine training run. Every machine runs this with the same config and the
# same discovery server; each role is a separate DDS participant (the learner's, the service's, the workers').
#
#   deploy/launch/train_node.sh ROLE CONFIG [options]
#     ROLE: learner | solver | workers | monitor
#     --server IP:PORT     discovery server (default: $ROS_DISCOVERY_SERVER; none: multicast discovery)
#     --first K --count N  workers: this machine runs workers K .. K+N-1 of the run (run.workers in all)
#     --value-functions local|remote|auto   workers: where the value functions come from (default auto)
#     --domain N           DDS domain (default: $HJARL_DOMAIN_ID or 0)
#     --transport T        automatic | udp | shm (default automatic)
#     --set KEY=VALUE      config overrides, passed to every process (repeatable)
#   Logs go to $HJARL_LOG_DIR (default results/logs/<role>-<host>-<n>.log); the script waits for its processes
#   and stops them all on Ctrl-C.
#
# A whole run on three machines (A: server, learner, solver; B and C: two workers each, run.workers = 4):
#   A$ deploy/launch/discovery_server.sh 0.0.0.0 11811 &
#   A$ deploy/launch/train_node.sh solver  configs/train/sig_hjarl.yaml --server A:11811 &
#   A$ deploy/launch/train_node.sh learner configs/train/sig_hjarl.yaml --server A:11811 --set run.workers=4
#   B$ deploy/launch/train_node.sh workers configs/train/sig_hjarl.yaml --server A:11811 --first 0 --count 2 --set run.workers=4
#   C$ deploy/launch/train_node.sh workers configs/train/sig_hjarl.yaml --server A:11811 --first 2 --count 2 --set run.workers=4
#   any$ deploy/launch/train_node.sh monitor configs/train/sig_hjarl.yaml --server A:11811
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN="${HJARL_BIN:-build/bin}"

[ $# -ge 2 ] || { sed -n '2,20p' "$0" >&2; exit 2; }
role="$1"; config="$2"; shift 2
server="${ROS_DISCOVERY_SERVER:-}"; first=0; count=1; vf=auto; transport=automatic
domain="${HJARL_DOMAIN_ID:-0}"; sets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --server) server="$2"; shift 2 ;;
    --first) first="$2"; shift 2 ;;
    --count) count="$2"; shift 2 ;;
    --value-functions) vf="$2"; shift 2 ;;
    --domain) domain="$2"; shift 2 ;;
    --transport) transport="$2"; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    *) echo "train_node.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
[ -f "$config" ] || { echo "train_node.sh: config $config does not exist" >&2; exit 2; }
if [ -n "$server" ]; then export ROS_DISCOVERY_SERVER="$server"; fi
logs="${HJARL_LOG_DIR:-results/logs}"; mkdir -p "$logs"
host="$(hostname)"
dds=(--domain "$domain" --transport "$transport")
pids=()
stop() { for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done; }
trap stop INT TERM

case "$role" in
  learner)
    "$BIN/hjarl-learner" --config "$config" "${sets[@]}" "${dds[@]}" 2> >(tee "$logs/learner-$host.log" >&2) &
    pids+=($!) ;;
  solver)
    vf_dir="$(grep -E '^\s*value_function_dir:' "$config" | awk '{print $2}' || true)"
    solve="$(grep -E '^\s*solve_config:' "$config" | awk '{print $2}' || true)"
    "$BIN/hjarl-solver" serve --dir "${vf_dir:-results/value_functions}" --config "${solve:-configs/sig_game.yaml}" \
      "${dds[@]}" > "$logs/solver-$host.log" 2>&1 &
    pids+=($!) ;;
  workers)
    for ((k = first; k < first + count; k++)); do
      "$BIN/hjarl-worker" --config "$config" --index "$k" --value-functions "$vf" "${sets[@]}" "${dds[@]}" \
        > "$logs/worker-$host-$k.log" 2>&1 &
      pids+=($!)
    done ;;
  monitor)
    exec "$BIN/hjarl-monitor" "${dds[@]}" ;;
  *) echo "train_node.sh: role must be learner, solver, workers or monitor, not '$role'" >&2; exit 2 ;;
esac
echo "train_node.sh: $role on $host: ${#pids[@]} process(es), logs in $logs" >&2
status=0
for p in "${pids[@]}"; do wait "$p" || status=$?; done
exit "$status"
