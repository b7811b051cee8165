#!/usr/bin/env bash
# The docker-compose training run, for real (ctest label docker): a private Docker engine
# (engine.sh), the buckrl image built from this tree, deploy/docker-compose.yml run with a
# learner and two scaled actors on a short budget, DDS Security on. Passes when the host's run
# folder holds a best.ckpt that this build's `buckrl eval` scores, the two actors were given
# distinct indices, a monitor container saw the run's topics, every container exited by itself
# with code 0, and `docker-compose down` left nothing running. Exit 77 (ctest: skipped) only
# where no Docker engine can run at all, saying so loudly.
#   compose_test.sh SOURCE_DIR WORK_DIR BIN_DIR
set -euo pipefail

src="$(realpath "${1:?source dir}")"
work="$(realpath -m "${2:?work dir}")"
bin="$(realpath "${3:?bin dir}")"
engine="$src/tests/docker/engine.sh"
t0=$SECONDS
say() { printf 'compose_test [%4d s]: %s\n' "$((SECONDS - t0))" "$*"; }
skip() {
  printf '\n*** compose_test SKIPPED: %s ***\n\n' "$*" | tee /dev/stderr
  exit 77
}
fail() {
  say "FAILED: $*"
  exit 1
}

[ "$(id -u)" -eq 0 ] || skip "a private Docker engine needs root"
for tool in dockerd /usr/bin/docker docker-compose debootstrap; do
  command -v "$tool" >/dev/null || skip "$tool is missing (./buckrl.sh test installs docker.io, docker-compose and debootstrap)"
done
[ -e /sys/fs/cgroup ] || skip "no cgroup file system: containers cannot run here"

mkdir -p "$work"
engine_dir="$work/engine"
export DOCKER_HOST
DOCKER_HOST="$("$engine" start "$engine_dir")" || skip "dockerd does not start here (see $engine_dir/dockerd.log)"
docker=/usr/bin/docker
project="buckrl-test-$$"
compose=(docker-compose -p "$project" -f "$src/deploy/docker-compose.yml")
run_id="compose-test-$$"
export BUCKRL_IMAGE=buckrl:test BUCKRL_RUN_ID="$run_id" BUCKRL_DOMAIN=$((200 + $$ % 30))
export BUCKRL_RUNS="$work/runs" BUCKRL_KEYSTORE="$work/keystore" BUCKRL_ACTORS=2
# Long enough for the healthcheck (every 5 s) and then a monitor container (several seconds to
# start, 5 s to listen) to see the run while it trains: about 60 s of training on 2 cores. With
# 20 s the actors had sometimes finished (and exited) before the monitor listened.
export BUCKRL_TRANSITIONS=6000000

cleanup() {
  local rc=$?
  "${compose[@]}" --profile tools down --volumes --remove-orphans >"$work/down.log" 2>&1 || true
  "$engine" stop "$engine_dir" || true
  say "done in $((SECONDS - t0)) s (exit $rc)"
}
trap cleanup EXIT

"$engine" base "$engine_dir"
say "base image ready"
if ! "$docker" build --network host -f "$src/deploy/docker/Dockerfile" -t "$BUCKRL_IMAGE" "$src" \
  >"$work/build.log" 2>&1; then
  tail -n 30 "$work/build.log"
  fail "docker build (log: $work/build.log)"
fi
say "image $BUCKRL_IMAGE built ($("$docker" image inspect -f '{{.Size}}' "$BUCKRL_IMAGE") bytes)"
# The engine's cache in build/docker outlives the run: with the vfs driver every layer is a full
# copy, and each earlier build's image, now untagged, would stay (74 GB after a day of runs
# filled the disk). Keep only what the current image and its build cache use.
"$docker" image prune -f >/dev/null 2>&1 || true

# The multi-host file cannot run on one machine; compose checks it, and that it refuses to start
# without the peers it needs.
BUCKRL_PEERS=10.0.0.2 BUCKRL_INTERFACE=eth0 docker-compose -f "$src/deploy/docker-compose.hosts.yml" config -q ||
  fail "deploy/docker-compose.hosts.yml does not validate"
if docker-compose -f "$src/deploy/docker-compose.hosts.yml" config -q 2>/dev/null; then
  fail "deploy/docker-compose.hosts.yml accepts a missing BUCKRL_PEERS"
fi

rm -rf "$BUCKRL_RUNS" "$BUCKRL_KEYSTORE"
mkdir -p "$BUCKRL_RUNS" "$BUCKRL_KEYSTORE"
chown 1000:1000 "$BUCKRL_RUNS" "$BUCKRL_KEYSTORE"  # the image's non-root user
"${compose[@]}" up -d --scale actor=2 >"$work/up.log" 2>&1 || { cat "$work/up.log"; fail "compose up"; }
say "compose up: learner and 2 actors"

learner="$("${compose[@]}" ps -q learner)"
[ -n "$learner" ] || fail "no learner container"
healthy=""
for _ in $(seq 1 120); do
  state="$("$docker" inspect -f '{{.State.Status}} {{if .State.Health}}{{.State.Health.Status}}{{end}}' "$learner")"
  case "$state" in
    "running healthy") healthy=yes; break ;;
    exited*) break ;;
  esac
  sleep 1
done
[ -n "$healthy" ] || { "${compose[@]}" logs --no-color | tail -n 40; fail "the learner never became healthy ($state)"; }
say "learner healthy (ingesting)"

# Secure discovery of the actors (idle-priority processes beside a training learner) can take
# longer than one listening window: up to three windows of 5 s before the test gives up.
seen=""
for attempt in 1 2 3; do
  "${compose[@]}" run --rm monitor topics --duration 5 >"$work/topics.txt" 2>&1 ||
    { cat "$work/topics.txt"; fail "monitor topics"; }
  missing=""
  for want in buckrl-learner buckrl-actor buckrl_weights buckrl_transitions buckrl_learner_stats; do
    grep -q "$want" "$work/topics.txt" || missing="$missing $want"
  done
  [ -z "$missing" ] && { seen=1; break; }
  say "monitor window $attempt did not see:$missing"
done
[ -n "$seen" ] || { cat "$work/topics.txt"; fail "the monitor container did not see$missing"; }
say "a monitor container saw the run's participants and topics"

code="$(timeout 900 "$docker" wait "$learner")" || fail "the learner did not end within 15 min"
"${compose[@]}" logs --no-color >"$work/compose.log" 2>&1 || true
[ "$code" = 0 ] || { tail -n 40 "$work/compose.log"; fail "the learner exited with $code"; }
say "the learner ended the run by itself"
for c in $("${compose[@]}" ps -q actor); do
  actor_code="$(timeout 60 "$docker" wait "$c")" || fail "actor $c still runs a minute after the run ended"
  [ "$actor_code" = 0 ] || { tail -n 40 "$work/compose.log"; fail "actor $c exited with $actor_code"; }
done
say "both actors stopped by themselves with exit 0"
grep -q "gave index 0 of 2" "$work/compose.log" && grep -q "gave index 1 of 2" "$work/compose.log" ||
  { grep "gave index" "$work/compose.log"; fail "the actors were not given indices 0 and 1"; }

run_dir="$BUCKRL_RUNS/$run_id"
for f in best.ckpt policy.ckpt curves.csv report.txt; do
  [ -s "$run_dir/$f" ] || fail "the host's run folder lacks $f"
done
grep -q "paper-900w" "$run_dir/report.txt" || fail "report.txt does not score paper-900w"
"$bin/buckrl" eval --policy "$run_dir/best.ckpt" -s paper-900w >"$work/eval.txt" 2>&1 ||
  { cat "$work/eval.txt"; fail "buckrl eval refused the run's best.ckpt"; }
say "buckrl eval scores the host's best.ckpt: $(grep -m1 '^dqn:' "$work/eval.txt")"

"${compose[@]}" --profile tools down --volumes --remove-orphans >"$work/down.log" 2>&1 || fail "compose down"
left="$("$docker" ps -aq --filter "label=com.docker.compose.project=$project")"
[ -z "$left" ] || fail "containers left after down: $left"
say "docker-compose down left nothing running"
say "PASSED"
