#!/usr/bin/env bash
# Runs one session on this machine: every agent of the scenario as its own process, then the
# blackboard in the foreground. Agents stop with the session; Ctrl-C stops everything.
# Usage: deploy/run-scenario.sh [--viewer] [SCENARIO.yaml | --from-ompl PROBLEM.cfg] [dmu-blackboard options...]
# --viewer: also dmu-viewer on http://127.0.0.1:$DMU_VIEWER_PORT/ (default 8080), the session in
# realtime at 20 ticks a second and held until Start is pressed in the page; the viewer stays
# after the session ends, until Ctrl-C.
# The DDS domain is $DMU_DOMAIN, or the first of 1-19 no other session of this host holds (a
# lock file in /tmp, held while the session runs), so that sessions on one host never meet.
# Those domains' UDP ports stay below Linux's ephemeral port range (docs/architecture.md).
# An agent of kind operator runs as dmu-operator with the options in $DMU_OPERATOR (default: the
# SpaceMouse through spacenavd), e.g. DMU_OPERATOR="--replay FILE"; DMU_OPERATOR=none starts
# none (run dmu-operator yourself: in another terminal for the keyboard, or on another host).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bb="$root/build/blackboard_server/dmu-blackboard"
agent="$root/build/agents/dmu-agent"
operator="$root/build/operator_bridge/dmu-operator"
viewer="$root/build/viewer/dmu-viewer"
with_viewer=false
if [[ ${1:-} == --viewer ]]; then
  with_viewer=true
  shift
  [[ -x $viewer ]] || { echo "run-scenario: build the viewer first (deploy/build.sh)" >&2; exit 1; }
fi
[[ -x $bb && -x $agent && -x $operator ]] || { echo "run-scenario: build first (deploy/build.sh)" >&2; exit 1; }

if [[ -z ${DMU_DOMAIN:-} ]]; then
  for d in $(seq 1 19); do
    exec {lock}>"/tmp/dmu-session-domain-$d.lock"
    if flock -n "$lock"; then
      DMU_DOMAIN=$d
      break
    fi
    exec {lock}>&-
  done
  [[ -n ${DMU_DOMAIN:-} ]] || { echo "run-scenario: DDS domains 1-19 are all in use on this host; set DMU_DOMAIN" >&2; exit 1; }
fi
export DMU_DOMAIN

agents_out=$("$bb" "$@" --print-agents) || exit $?
mapfile -t agents <<<"$agents_out"
pids=()
cleanup() { ((${#pids[@]})) && kill "${pids[@]}" 2>/dev/null; wait 2>/dev/null || true; }
trap cleanup EXIT INT TERM
for line in "${agents[@]}"; do
  read -r kind id <<<"$line"
  if [[ $kind == operator && ${DMU_OPERATOR:-} == none ]]; then
    echo "run-scenario: start the operator yourself: build/operator_bridge/dmu-operator --id $id (DMU_DOMAIN=$DMU_DOMAIN)"
    continue
  elif [[ $kind == operator ]]; then
    # shellcheck disable=SC2086  # DMU_OPERATOR is a list of options
    "$operator" --id "$id" ${DMU_OPERATOR:-} &
  else
    "$agent" "$kind" --id "$id" --quiet &
  fi
  pids+=($!)
done
echo "run-scenario: ${#agents[@]} agent processes started on DDS domain $DMU_DOMAIN"
bb_args=("$@")
if $with_viewer; then
  "$viewer" --port "${DMU_VIEWER_PORT:-8080}" --quiet &
  pids+=($!)
  # Realtime, slow enough to watch, waiting for the Start button.
  bb_args=(--mode realtime --tick-period 0.05 --hold "$@")
  sleep 0.5
  echo "run-scenario: open the address above in a browser, then press Start (Ctrl-C ends it all)"
fi
set +e
"$bb" "${bb_args[@]}"
code=$?
if $with_viewer && kill -0 "${pids[-1]}" 2>/dev/null; then
  echo "run-scenario: the session is over (exit $code); the viewer stays on for a look, Ctrl-C quits"
  wait "${pids[-1]}"
fi
exit $code
