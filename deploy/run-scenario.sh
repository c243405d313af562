#!/usr/bin/env bash
# Runs one session on this machine: every agent of the scenario as its own process, then the
# blackboard in the foreground. Agents stop with the session; Ctrl-C stops everything.
# Usage: deploy/run-scenario.sh [SCENARIO.yaml | --from-ompl PROBLEM.cfg] [dmu-blackboard options...]
# The DDS domain is $DMU_DOMAIN, or a random one so that sessions on one host never meet.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bb="$root/build/blackboard_server/dmu-blackboard"
agent="$root/build/agents/dmu-agent"
[[ -x $bb && -x $agent ]] || { echo "run-scenario: build first (deploy/build.sh)" >&2; exit 1; }

export DMU_DOMAIN=${DMU_DOMAIN:-$((100 + RANDOM % 100))}

agents_out=$("$bb" "$@" --print-agents) || exit $?
mapfile -t agents <<<"$agents_out"
pids=()
cleanup() { ((${#pids[@]})) && kill "${pids[@]}" 2>/dev/null; wait 2>/dev/null || true; }
trap cleanup EXIT INT TERM
for line in "${agents[@]}"; do
  read -r kind id <<<"$line"
  "$agent" "$kind" --id "$id" --quiet &
  pids+=($!)
done
echo "run-scenario: ${#agents[@]} agent processes started on DDS domain $DMU_DOMAIN"
set +e
"$bb" "$@"
code=$?
exit $code
