#!/usr/bin/env bash
# A session spread over test hosts on this machine (network namespaces, deploy/netns-hosts.sh):
# the cooperative session of scenarios/cooperative.yaml — two operators on two hosts, each
# replaying a recording that drives its own actor, the automatic agents on a third, the
# blackboard (and the viewer) on a fourth — with packet loss and a partition if asked.
#
#   deploy/run-multihost.sh [options]
#     --loss PERCENT        drop PERCENT % of the packets every host receives (nftables)
#     --partition I:AT:FOR  cut host I off AT seconds after the start, for FOR seconds, then heal
#     --realtime PERIOD     realtime at PERIOD seconds a tick instead of lockstep (time for faults)
#     --viewer              dmu-viewer on host 1, for a browser on this machine (printed address)
#     --compare             also run the session on this machine alone (lockstep) and compare
#                           the trajectories: exit 1 unless identical
#     --net NET             test network 10.77.NET.0/24 (default 40); --keep: leave the hosts up
#     --out DIR             results folder (default results/multihost-<date>)
# Host 1: dmu-blackboard (+ dmu-viewer); 2: op-cart; 3: op-crate; 4: the automatic agents.
# Needs root, iproute2, nftables and a build (deploy/build.sh). Results under results/multihost-*.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
b=$root/build
hosts=$root/deploy/netns-hosts.sh
scenario=$root/scenarios/cooperative.yaml
loss=0 partition="" period="" viewer=false compare=false net=40 keep=false out=
usage() { sed -n '2,18p' "$0" | sed 's/^# \{0,1\}//'; exit "${1:-2}"; }
while (($#)); do
  case $1 in
    --loss) loss=$2; shift 2 ;;
    --partition) partition=$2; shift 2 ;;
    --realtime) period=$2; shift 2 ;;
    --viewer) viewer=true; shift ;;
    --compare) compare=true; shift ;;
    --net) net=$2; shift 2 ;;
    --keep) keep=true; shift ;;
    --out) out=$2; shift 2 ;;
    -h|--help) usage 0 ;;
    *) echo "run-multihost: unknown option '$1'" >&2; usage ;;
  esac
done
[[ $net =~ ^[0-9]+$ && $net -le 253 ]] || { echo "run-multihost: --net takes 0..253" >&2; exit 2; }
[[ $loss =~ ^[0-9]+$ && $loss -le 100 ]] || { echo "run-multihost: --loss takes 0..100" >&2; exit 2; }
if [[ -n $partition && ! $partition =~ ^[1-4]:[0-9.]+:[0-9.]+$ ]]; then
  echo "run-multihost: --partition takes HOST:AT:FOR (host 1-4, seconds), e.g. 4:2:3" >&2; exit 2
fi
for exe in blackboard_server/dmu-blackboard agents/dmu-agent operator_bridge/dmu-operator viewer/dmu-viewer; do
  [[ -x $b/$exe ]] || { echo "run-multihost: build first (deploy/build.sh): no $b/$exe" >&2; exit 1; }
done
prefix=dmum$net
export DMU_DOMAIN=${DMU_DOMAIN:-$((net % 200 + 1))}
stamp=$(date +%Y%m%d-%H%M%S)
out=${out:-$root/results/multihost-$stamp}
mkdir -p "$out"
pids=()
cleanup() {
  ((${#pids[@]})) && kill "${pids[@]}" 2>/dev/null || true
  wait 2>/dev/null || true
  $keep || "$hosts" down "$prefix" 2>/dev/null || true
}
trap cleanup EXIT
trap 'cleanup; exit 130' INT
trap 'cleanup; exit 143' TERM

bb_args=("$scenario" --quiet)
[[ -n $period ]] && bb_args+=(--mode realtime --tick-period "$period")

# One session: the blackboard in the foreground of `on 1`, every other process in the background.
session() {  # session NAME RUNNER...  (RUNNER: a command prefix per host, or nothing for local)
  local name=$1 local_run=$2
  local on=("$hosts" run "$prefix")
  start() {  # start HOST LOG CMD...
    local host=$1 log=$2; shift 2
    if [[ $local_run == local ]]; then "$@" >"$out/$name-$log.log" 2>&1 &
    else "${on[@]}" "$host" "$@" >"$out/$name-$log.log" 2>&1 & fi
    pids+=($!)
  }
  if [[ $local_run == local ]]; then
    "$b/blackboard_server/dmu-blackboard" "${bb_args[@]}" --results "$out/$name" >"$out/$name-blackboard.log" 2>&1 &
  else
    "${on[@]}" 1 "$b/blackboard_server/dmu-blackboard" "${bb_args[@]}" --results "$out/$name" >"$out/$name-blackboard.log" 2>&1 &
  fi
  local bb=$!
  pids+=("$bb")
  if $viewer && [[ $local_run != local ]]; then
    start 1 viewer "$b/viewer/dmu-viewer" --bind 0.0.0.0 --port 8080 --quiet
    echo "run-multihost: the viewer is at http://$("$hosts" addr "$net" 1):8080/"
  fi
  start 2 op-cart "$b/operator_bridge/dmu-operator" --id op-cart --replay "$root/scenarios/cooperative/op-cart.rec"
  start 3 op-crate "$b/operator_bridge/dmu-operator" --id op-crate --replay "$root/scenarios/cooperative/op-crate.rec"
  for a in pull-cart:attraction keep-cart:repulsion pull-crate:attraction keep-crate:repulsion; do
    start 4 "${a%%:*}" "$b/agents/dmu-agent" "${a#*:}" --id "${a%%:*}" --quiet
  done
  if [[ -n $partition && $local_run != local ]]; then
    IFS=: read -r ph pat pfor <<<"$partition"
    (sleep "$pat"; "$hosts" partition "$prefix" "$ph" on; echo "run-multihost: host $ph cut off";
     sleep "$pfor"; "$hosts" partition "$prefix" "$ph" off; echo "run-multihost: host $ph healed") &
    pids+=($!)
  fi
  set +e
  wait "$bb"
  local code=$?
  # The session's other processes end with it (or are ended): none may join the next one.
  ((${#pids[@]})) && kill "${pids[@]}" 2>/dev/null
  wait 2>/dev/null
  pids=()
  set -e
  echo "run-multihost: $name: the blackboard exited with $code ($(grep -m1 '^result:' "$out/$name-blackboard.log" || true))"
  return $code
}

"$hosts" up "$prefix" 4 "$net" $($viewer && echo --root)
if ((loss > 0)); then
  for h in 1 2 3 4; do "$hosts" loss "$prefix" "$h" "$loss"; done
  echo "run-multihost: $loss % of the packets every host receives are dropped"
fi
code=0
session spread hosts || code=$?
if $compare; then
  [[ -z $period ]] || { echo "run-multihost: --compare needs lockstep (no --realtime)" >&2; exit 2; }
  session alone local || code=$?
  if cmp -s "$out/spread/trajectory.csv" "$out/alone/trajectory.csv"; then
    echo "run-multihost: the trajectories over 4 hosts and on one are identical"
  else
    echo "run-multihost: the trajectories differ ($out/spread, $out/alone)" >&2
    code=1
  fi
fi
echo "run-multihost: results in $out"
exit $code
