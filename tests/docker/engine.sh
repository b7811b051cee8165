#!/usr/bin/env bash
# A private Docker engine for the tests, under DIR (a folder of the build tree):
#   engine.sh start DIR   start dockerd (or reuse the one this script started there, by pid);
#                         prints the DOCKER_HOST to use
#   engine.sh stop DIR    stop it by pid and remove its runtime files; the image cache in
#                         DIR/data stays for the next run (BUCKRL_DOCKER_FRESH=1 removes it)
#   engine.sh base DIR    make the debian:12 base image without a registry: debootstrap from
#                         the Debian mirror apt's own sources name, then docker import
# Needs root and Debian's docker.io and debootstrap (./buckrl.sh test installs them).
set -euo pipefail

what="${1:?usage: engine.sh start|stop|base DIR}"
dir="$(realpath -m "${2:?usage: engine.sh start|stop|base DIR}")"
sock="$dir/docker.sock"
pidfile="$dir/dockerd.pid"
docker=/usr/bin/docker  # Debian's client, the engine's own version
export DOCKER_HOST="unix://$sock"

log() { printf 'engine.sh: %s\n' "$*" >&2; }

running_pid() {
  local pid
  [ -f "$pidfile" ] || return 1
  pid="$(cat "$pidfile")"
  [ -n "$pid" ] && [ -d "/proc/$pid" ] && grep -q dockerd "/proc/$pid/comm" 2>/dev/null || return 1
  echo "$pid"
}

start() {
  mkdir -p "$dir/data" "$dir/exec"
  if pid="$(running_pid)"; then
    log "reusing dockerd pid $pid"
  else
    rm -f "$pidfile" "$sock"
    if [ "${BUCKRL_DOCKER_FRESH:-0}" = 1 ]; then rm -rf "$dir/data" && mkdir -p "$dir/data"; fi
    # vfs: no overlay mounts needed; no iptables: the tests' containers talk on one bridge
    # and reach the mirror through the host network at build time only.
    setsid dockerd --data-root "$dir/data" --exec-root "$dir/exec" --pidfile "$pidfile" \
      -H "$DOCKER_HOST" --storage-driver vfs --iptables=false >"$dir/dockerd.log" 2>&1 </dev/null &
    local i
    for i in $(seq 1 120); do
      if "$docker" info >/dev/null 2>&1; then break; fi
      sleep 0.5
    done
    if ! "$docker" info >/dev/null 2>&1; then
      tail -n 20 "$dir/dockerd.log" >&2
      log "dockerd did not come up within 60 s (log: $dir/dockerd.log)"
      exit 1
    fi
    log "dockerd pid $(cat "$pidfile") ready"
  fi
  echo "$DOCKER_HOST"
}

stop() {
  local pid i
  if pid="$(running_pid)"; then
    kill "$pid"
    for i in $(seq 1 60); do
      [ -d "/proc/$pid" ] || break
      sleep 0.5
    done
    [ -d "/proc/$pid" ] && kill -9 "$pid"
    log "dockerd pid $pid stopped"
  fi
  # dockerd leaves mounts behind (its netns folder, a bind of the data root) that would keep
  # the build tree from being removed.
  awk -v d="$dir/" 'index($2, d) == 1 { print $2 }' /proc/mounts | sort -r | xargs -r -n1 umount -l
  rm -rf "$dir/exec" "$sock" "$pidfile"
}

base() {
  if "$docker" image inspect debian:12 >/dev/null 2>&1; then
    log "debian:12 is cached"
    return 0
  fi
  local mirror
  mirror="$(apt-get indextargets --format '$(REPO_URI) $(RELEASE)' 2>/dev/null |
    awk '$2 == "bookworm" { print $1; exit }')"
  [ -n "$mirror" ] || { log "apt's sources name no bookworm mirror"; exit 1; }
  log "debootstrap bookworm from $mirror"
  rm -rf "$dir/rootfs"
  debootstrap --variant=minbase bookworm "$dir/rootfs" "$mirror" >"$dir/debootstrap.log" 2>&1 ||
    { tail -n 20 "$dir/debootstrap.log" >&2; log "debootstrap failed"; exit 1; }
  tar -C "$dir/rootfs" -c . | "$docker" import - debian:12 >/dev/null
  rm -rf "$dir/rootfs"
  log "debian:12 imported"
}

case "$what" in
  start) start ;;
  stop) stop ;;
  base) base ;;
  *) log "unknown command $what (start, stop or base)"; exit 2 ;;
esac
