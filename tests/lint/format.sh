#!/usr/bin/env bash
# Fails naming every C++ file under ROOT that clang-format (the repository's .clang-format)
# would change.
set -euo pipefail
root="${1:?usage: format.sh ROOT}"
cd "$root"
mapfile -t files < <(find actor learner common tools tests -name '*.cpp' -o -name '*.hpp' | sort)
[ "${#files[@]}" -gt 0 ] || { echo "format.sh: no sources under $root" >&2; exit 1; }
if ! clang-format --dry-run --Werror "${files[@]}" 2>/tmp/buckrl-format.$$; then
  grep -o '^[^:]*:[0-9]*' /tmp/buckrl-format.$$ | sort -u -t: -k1,1 | sed 's/^/not clang-format clean: /'
  rm -f /tmp/buckrl-format.$$
  exit 1
fi
rm -f /tmp/buckrl-format.$$
echo "${#files[@]} files clang-format clean"
