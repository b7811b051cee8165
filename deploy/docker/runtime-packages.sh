#!/usr/bin/env bash
# runtime-packages.sh BINARY...: the Debian packages owning the shared libraries the binaries
# load, one per line (the Docker image's runtime stage installs these and nothing else).
set -euo pipefail
for lib in $(ldd "$@" | awk '/=> \//{print $3}' | sort -u); do
  # Matched in its own multiarch folder, or /usr/lib32 copies would match too.
  dpkg -S "*/$(basename "$(dirname "$lib")")/$(basename "$lib")" 2>/dev/null | sed 's/: .*//' ||
    { echo "runtime-packages.sh: no package owns $lib" >&2; exit 1; }
done | tr ',' '\n' | tr -d ' ' | sed 's/:[a-z0-9]*$//' | sort -u
