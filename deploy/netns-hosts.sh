#!/usr/bin/env bash
# Test hosts on one machine: N network namespaces joined by veth pairs to a bridge (in a
# namespace of its own), addresses 10.77.NET.1..N/24 — the project's own test network, routed
# nowhere. Used by the tests of remote operators (and sessions across hosts) to run processes
# on "other machines" without other machines.
#
#   netns-hosts.sh up PREFIX N NET [--no-multicast] [--root]
#                                                     make PREFIX-h1..PREFIX-hN (NET: 0-255);
#                                                     --root: this machine joins as 10.77.NET.254
#                                                     (a browser here reaches a viewer there)
#   netns-hosts.sh down PREFIX                        remove them (and the bridge)
#   netns-hosts.sh run PREFIX I CMD...                run CMD on host I
#   netns-hosts.sh addr NET I                         print host I's address
#   netns-hosts.sh loss PREFIX I PERCENT              drop PERCENT % of the packets host I
#                                                     receives from the network (0: none)
#   netns-hosts.sh partition PREFIX I on|off          cut host I off the network, or heal it
#
# --no-multicast drops every multicast packet in and out of each host (nftables), as on
# networks that do not carry it: DDS discovery then needs unicast peers
# (deploy/dds/unicast-peers.xml). Loss and partitions are nftables rules in the host (on its
# network interface only: a host's own processes still talk over loopback). Needs root,
# iproute2 and, for --no-multicast, loss and partition, nftables.
set -euo pipefail

usage() { sed -n '2,22p' "$0" | sed 's/^# \{0,1\}//'; exit "${1:-2}"; }
die() { echo "netns-hosts: $*" >&2; exit 1; }

addr() { echo "10.77.$1.$2"; }

up() {
  local prefix=$1 n=$2 net=$3 multicast="" with_root=false
  # Names of interfaces hold at most 15 characters: PREFIX-rp must fit.
  [[ $prefix =~ ^[a-z0-9]{1,10}$ ]] || die "PREFIX must be 1-10 lowercase letters or digits, not '$prefix'"
  for flag in "${@:4}"; do
    case $flag in
      --no-multicast) multicast=$flag ;;
      --root) with_root=true ;;
      *) die "unknown option '$flag'" ;;
    esac
  done
  [[ $n =~ ^[0-9]+$ && $n -ge 1 && $n -le 200 ]] || die "N must be 1..200, not '$n'"
  [[ $net =~ ^[0-9]+$ && $net -le 255 ]] || die "NET must be 0..255, not '$net'"
  [[ $(id -u) -eq 0 ]] || die "needs root (network namespaces)"
  command -v ip >/dev/null || die "needs iproute2 (ip)"
  if [[ $multicast == --no-multicast ]]; then command -v nft >/dev/null || die "needs nftables (nft)"; fi
  down "$prefix" 2>/dev/null || true
  local sw="$prefix-sw"
  ip netns add "$sw"
  ip -n "$sw" link add br0 type bridge
  ip -n "$sw" link set br0 up
  for i in $(seq 1 "$n"); do
    local h="$prefix-h$i"
    ip netns add "$h"
    # Interface names are per namespace: the same short names in every host.
    ip link add "v$$a$i" type veth peer name "v$$b$i"
    ip link set "v$$a$i" netns "$h"
    ip link set "v$$b$i" netns "$sw"
    ip -n "$h" link set "v$$a$i" name eth0
    ip -n "$sw" link set "v$$b$i" name "p$i"
    ip -n "$sw" link set "p$i" master br0 up
    ip -n "$h" addr add "$(addr "$net" "$i")/24" dev eth0
    ip -n "$h" link set eth0 up
    ip -n "$h" link set lo up
    if [[ $multicast == --no-multicast ]]; then
      ip netns exec "$h" nft -f - <<'EOF'
table inet dmu_no_multicast {
  chain out { type filter hook output priority 0; ip daddr 224.0.0.0/4 drop; }
  chain in { type filter hook input priority 0; ip daddr 224.0.0.0/4 drop; }
}
EOF
    fi
  done
  if $with_root; then
    ip link add "$prefix-r" type veth peer name "$prefix-rp"
    ip link set "$prefix-rp" netns "$sw"
    ip -n "$sw" link set "$prefix-rp" master br0 up
    ip addr add "$(addr "$net" 254)/24" dev "$prefix-r"
    ip link set "$prefix-r" up
  fi
}

down() {
  local prefix=$1
  ip link del "$prefix-r" 2>/dev/null || true
  for ns in $(ip netns list 2>/dev/null | awk '{print $1}' | grep -E "^$prefix-(h[0-9]+|sw)$" || true); do
    # Processes left in a host would keep it alive: stop them first.
    for pid in $(ip netns pids "$ns" 2>/dev/null); do kill -9 "$pid" 2>/dev/null || true; done
    ip netns del "$ns"
  done
}

host_of() {
  local prefix=$1 i=$2
  ip netns list 2>/dev/null | awk '{print $1}' | grep -qx "$prefix-h$i" || die "no host $prefix-h$i (netns-hosts.sh up first)"
  command -v nft >/dev/null || die "needs nftables (nft)"
  echo "$prefix-h$i"
}

# Random drops of what arrives on eth0: both directions of every exchange with another host
# lose packets, since each end drops on receipt.
loss() {
  local h percent=$3
  h=$(host_of "$1" "$2")
  [[ $percent =~ ^[0-9]+$ && $percent -le 100 ]] || die "PERCENT must be 0..100, not '$percent'"
  ip netns exec "$h" nft delete table inet dmu_loss 2>/dev/null || true
  ((percent == 0)) && return 0
  ip netns exec "$h" nft -f - <<EOF
table inet dmu_loss {
  chain in { type filter hook input priority -10; iifname "eth0" numgen random mod 100 < $percent drop; }
}
EOF
}

partition() {
  local h state=$3
  h=$(host_of "$1" "$2")
  ip netns exec "$h" nft delete table inet dmu_partition 2>/dev/null || true
  case $state in
    on)
      ip netns exec "$h" nft -f - <<'EOF'
table inet dmu_partition {
  chain in { type filter hook input priority -20; iifname "eth0" drop; }
  chain out { type filter hook output priority -20; oifname "eth0" drop; }
}
EOF
      ;;
    off) ;;
    *) die "partition: on or off, not '$state'" ;;
  esac
}

[[ $# -ge 1 ]] || usage
case $1 in
  up) [[ $# -ge 4 ]] || usage; shift; up "$@" ;;
  down) [[ $# -eq 2 ]] || usage; down "$2" ;;
  run) [[ $# -ge 4 ]] || usage; prefix=$2 i=$3; shift 3; exec ip netns exec "$prefix-h$i" "$@" ;;
  addr) [[ $# -eq 3 ]] || usage; addr "$2" "$3" ;;
  loss) [[ $# -eq 4 ]] || usage; loss "$2" "$3" "$4" ;;
  partition) [[ $# -eq 4 ]] || usage; partition "$2" "$3" "$4" ;;
  -h|--help) usage 0 ;;
  *) usage ;;
esac
