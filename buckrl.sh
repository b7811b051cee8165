#!/usr/bin/env bash
# buckrl bootstrap: installs missing Debian packages, builds in build/, then runs a command.
#   ./buckrl.sh build            install + configure + build (Release)
#   ./buckrl.sh test             build, then the whole CTest suite
#   ./buckrl.sh train [ARGS...]  build, then `buckrl train ARGS...`
#   ./buckrl.sh bench            build, then the benchmarks
#   ./buckrl.sh python SCRIPT    build, then Debian's python3 SCRIPT with `import buckrl` ready
#   ./buckrl.sh deps GROUP...    only install the packages of groups build, tools, mcu, python, test
#   ./buckrl.sh packages GROUP   print a group's package names
#   ./buckrl.sh <cmd> [ARGS...]  build, then `buckrl <cmd> ARGS...` (eval, monitor, ...)
# BUCKRL_NATIVE=1 builds for this machine's CPU (-march=native) in build-native/: faster
# local runs; the default build, CI and the docker image stay portable (generic x86-64).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
native="${BUCKRL_NATIVE:-0}"
case "$native" in
  0 | 1) ;;
  *) echo "buckrl.sh: BUCKRL_NATIVE must be 0 or 1 (got $native)" >&2; exit 2 ;;
esac
default_dir="$root/build"
[ "$native" = 1 ] && default_dir="$root/build-native"
build_dir="${BUCKRL_BUILD_DIR:-$default_dir}"

# Debian 12 package names, the only list: deploy/docker/Dockerfile installs its build stage's
# through `./buckrl.sh deps build tools`. Keep in step with the find_package calls in
# CMakeLists.txt.
build_packages=(
  build-essential cmake pkg-config
  libeigen3-dev libsundials-dev
  cyclonedds-dev cyclonedds-tools
  libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev libtomlplusplus-dev nlohmann-json3-dev libspdlog-dev libfmt-dev
  libnlopt-dev
)
# Programs buckrl runs: plots and DDS Security keystores.
tool_packages=(gnuplot-nox openssl)
# The exported controller on a Cortex-M4F: a bare-metal cross toolchain with newlib, and QEMU
# to run the image processor-in-the-loop (buckrl export --target, buckrl eval -c pil:DIR).
mcu_packages=(gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm)
# `import buckrl`: the pybind11 module, for Debian's python3 with its numpy.
python_packages=(pybind11-dev python3-dev python3-numpy)
# What the tests need beyond that: a private Docker engine, a debian:12 base image made
# without a registry, network namespaces for the multi-host tests and benchmark, and the
# lint tests' python3 and clang-format.
test_packages=(docker.io docker-compose debootstrap iproute2 python3 clang-format)

log() { printf 'buckrl.sh: %s\n' "$*" >&2; }

# install_missing GROUP...: installs the packages of the groups (build, tools, test) that
# are missing.
install_missing() {
  local wanted=() group p
  for group in "$@"; do
    case "$group" in
      build) wanted+=("${build_packages[@]}") ;;
      tools) wanted+=("${tool_packages[@]}") ;;
      mcu) wanted+=("${mcu_packages[@]}") ;;
      python) wanted+=("${python_packages[@]}") ;;
      test) wanted+=("${test_packages[@]}") ;;
      *) log "unknown package group: $group (build, tools, mcu, python or test)"; exit 2 ;;
    esac
  done
  local missing=()
  for p in "${wanted[@]}"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
      missing+=("$p")
    fi
  done
  [ "${#missing[@]}" -eq 0 ] && return 0
  local sudo=()
  if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1; then
      sudo=(sudo)
    else
      log "missing packages: ${missing[*]}"
      log "not root and no sudo: install them as root with: apt-get install ${missing[*]}"
      exit 1
    fi
  fi
  log "installing: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  "${sudo[@]}" apt-get update -qq >/dev/null
  "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

build() {
  install_missing build tools mcu python
  if [ ! -f "$build_dir/CMakeCache.txt" ]; then
    mkdir -p "$build_dir"
    cmake -S "$root" -B "$build_dir" -DCMAKE_BUILD_TYPE=Release \
      -DBUCKRL_NATIVE="$([ "$native" = 1 ] && echo ON || echo OFF)" >"$build_dir/configure.log" 2>&1 ||
      { cat "$build_dir/configure.log" >&2; log "cmake configure failed"; exit 1; }
  fi
  # Quiet when nothing changed; the full log only when the build fails.
  local blog="$build_dir/build.log"
  if ! cmake --build "$build_dir" --parallel "$(nproc)" >"$blog" 2>&1; then
    grep -E 'error|Error' -A5 "$blog" | head -n 60 >&2
    log "build failed; full log: $blog"
    exit 1
  fi
}

cmd="${1:-help}"
[ $# -gt 0 ] && shift
case "$cmd" in
  build) build ;;
  test)
    install_missing test
    build
    cd "$build_dir"
    # Tests write their scratch files here (TEST_TMPDIR, see CMakeLists.txt), not in /tmp.
    rm -rf test-tmp && mkdir -p test-tmp
    exec ctest --output-on-failure --timeout 1500 -j "$(nproc)" "$@"
    ;;
  bench)
    build
    exec "$build_dir/bin/buckrl-bench" --benchmark_color=false "$@"
    ;;
  python)
    # The module is built for Debian's interpreter, the one python3-numpy installs into.
    build
    PYTHONPATH="$build_dir/python${PYTHONPATH:+:$PYTHONPATH}" exec /usr/bin/python3 "$@"
    ;;
  deps)
    # deps GROUP...: only the packages (the Dockerfile's build stage uses this).
    install_missing "${@:-build}"
    ;;
  packages)
    # packages GROUP...: the package names, one per line (the Dockerfile's runtime list).
    for group in "${@:-build}"; do
      case "$group" in
        build) printf '%s\n' "${build_packages[@]}" ;;
        tools) printf '%s\n' "${tool_packages[@]}" ;;
        mcu) printf '%s\n' "${mcu_packages[@]}" ;;
        python) printf '%s\n' "${python_packages[@]}" ;;
        test) printf '%s\n' "${test_packages[@]}" ;;
        *) log "unknown package group: $group (build, tools, mcu, python or test)"; exit 2 ;;
      esac
    done
    ;;
  help | -h | --help)
    sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'
    ;;
  *)
    build
    exec "$build_dir/bin/buckrl" "$cmd" "$@"
    ;;
esac
