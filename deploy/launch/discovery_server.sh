#!/usr/bin/env bash
# Runs a Fast DDS discovery server (server id 0) for multi-machine training, in the foreground.
#   deploy/launch/discovery_server.sh [LISTEN_IP] [PORT]      (defaults: 0.0.0.0 11811)
# Then, on every machine: export ROS_DISCOVERY_SERVER=<this host's IP>:PORT before starting hjarl-solver serve,
# hjarl-learner, hjarl-worker or hjarl-monitor (or use deploy/profiles/discovery_client.xml).
set -euo pipefail
ip="${1:-0.0.0.0}"
port="${2:-11811}"
command -v fast-discovery-server >/dev/null || { echo "fast-discovery-server not found: apt-get install fastdds-tools" >&2; exit 1; }
echo "discovery server 0 on ${ip}:${port}; clients: export ROS_DISCOVERY_SERVER=<server-ip>:${port}" >&2
# The binary behind `fastdds discovery` (whose Python wrapper does not pass signals on).
exec fast-discovery-server -i 0 -l "${ip}" -p "${port}"
