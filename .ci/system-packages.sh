#!/usr/bin/env bash
# Makes sure the Debian packages flexarm builds against are installed: installs them with
# apt-get where that is possible (root), otherwise stops with a message that names them.
# With --optional, the optional ones instead: chromium, in which the tests check the HTML
# pages (they skip, saying so, without it). Those never stop the build, and the Makefile
# installs them while the module compiles.
set -euo pipefail
if [ "${1:-}" = "--optional" ]; then
  optional=1
  packages=(chromium)
else
  optional=0
  packages=(libeigen3-dev libgtest-dev libsundials-dev)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

if command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" -eq 0 ]; then
  export DEBIAN_FRONTEND=noninteractive
  if [ $optional -eq 1 ]; then
    echo "flexarm: installing ${missing[*]} with apt-get while the build goes on (for the" \
      "browser checks of the HTML pages)" >&2
    if ! { apt-get update -qq &&
      apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null; }; then
      echo "flexarm: could not install ${missing[*]}; the browser checks will be skipped" >&2
    fi
    exit 0
  fi
  apt-get update -qq
  echo "flexarm: installing ${missing[*]} with apt-get" >&2
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
elif [ $optional -eq 1 ]; then
  echo "flexarm: ${missing[*]} not installed (needs root); the browser checks will be skipped" >&2
else
  echo "flexarm: missing system packages: ${missing[*]}" >&2
  echo "install them first, e.g.: sudo apt-get install ${missing[*]}" >&2
  exit 1
fi
