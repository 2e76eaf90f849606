#!/usr/bin/env bash
# Lets multicast through inside one internal Docker bridge network (DDS discovery of the `lan`
# profile between containers on it), or takes that rule away again:
#   tools/docker-multicast.sh allow NETWORK     (idempotent)
#   tools/docker-multicast.sh remove NETWORK
#   tools/docker-multicast.sh check NETWORK     exit 0 when nothing blocks multicast on it
#
# Why (measured, README "Containers"): for an `internal: true` network Docker 20.10 adds
#   -A DOCKER-ISOLATION-STAGE-1 ! -d <subnet> -i br-<id> -j DROP
# to the FORWARD chain. With br_netfilter loaded (net.bridge.bridge-nf-call-iptables = 1, as on
# this machine and on most Docker hosts) frames bridged between two containers of that network go
# through FORWARD too, and a datagram to 239.255.0.1 (SPDP, the multicast discovery of DDS) is
# "not for the subnet": dropped. Unicast inside the subnet passes, so the services in the shared
# namespace of `dds` see each other (shared memory, loopback), while a container of its own on the
# network never discovers them. The rule added here, in DOCKER-USER (which FORWARD runs first),
# accepts multicast that enters AND leaves the same bridge: nothing leaves the internal network.
# Needs root and iptables; nothing is done where the rule is not needed (no br_netfilter, or a
# network that is not internal).
set -euo pipefail
action="${1:-}"
network="${2:-}"
case "$action" in allow | remove | check) ;; *)
  echo "usage: $0 allow|remove|check NETWORK" >&2
  exit 2
  ;;
esac
[ -n "$network" ] || { echo "usage: $0 allow|remove|check NETWORK" >&2; exit 2; }

needed() {  # the isolation rule applies to bridged multicast on this network
  [ "$(docker network inspect -f '{{.Driver}} {{.Internal}}' "$network")" = "bridge true" ] || return 1
  [ "$(cat /proc/sys/net/bridge/bridge-nf-call-iptables 2>/dev/null || echo 0)" = 1 ] || return 1
  command -v iptables >/dev/null 2>&1 && iptables -n -L DOCKER-ISOLATION-STAGE-1 >/dev/null 2>&1
}
bridge() {
  local name
  name=$(docker network inspect -f '{{index .Options "com.docker.network.bridge.name"}}' "$network")
  if [ -z "$name" ] || [ "$name" = "<no value>" ]; then
    name="br-$(docker network inspect -f '{{.Id}}' "$network" | cut -c1-12)"
  fi
  echo "$name"
}

if [ "$action" != remove ] && ! needed; then exit 0; fi
if [ "$action" = remove ] && ! iptables -n -L DOCKER-USER >/dev/null 2>&1; then exit 0; fi
br=$(bridge)
rule=(DOCKER-USER -i "$br" -o "$br" -d 224.0.0.0/4 -m comment --comment "proxfusion: multicast inside $network" -j ACCEPT)
case "$action" in
  allow)
    iptables -C "${rule[@]}" 2>/dev/null || iptables -I "${rule[@]}"
    ;;
  remove)
    while iptables -C "${rule[@]}" 2>/dev/null; do iptables -D "${rule[@]}"; done
    ;;
  check)
    iptables -C "${rule[@]}" 2>/dev/null || {
      echo "docker-multicast: multicast between containers of $network is dropped by Docker's isolation rule (br_netfilter); run: $0 allow $network" >&2
      exit 1
    }
    ;;
esac
