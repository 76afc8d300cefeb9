#!/usr/bin/env bash
# Makes sure the Debian packages flexarm builds against are installed: installs them with
# apt-get where that is possible (root), otherwise stops with a message that names them.
# Optional: chromium, in which the tests check the HTML pages (they skip, saying so, without
# it); clang with libomp-dev, the faster compiler the Makefile picks when both are there.
set -euo pipefail
packages=(libeigen3-dev libgtest-dev libsundials-dev)
optional=(chromium clang libomp-dev)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
wanted=()
for p in "${optional[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || wanted+=("$p")
done
[ ${#missing[@]} -eq 0 ] && [ ${#wanted[@]} -eq 0 ] && exit 0

if command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" -eq 0 ]; then
  export DEBIAN_FRONTEND=noninteractive
  # a failed update stops the build only when a package it needs is missing
  apt-get update -qq || [ ${#missing[@]} -eq 0 ]
  if [ ${#missing[@]} -gt 0 ]; then
    echo "flexarm: installing ${missing[*]} with apt-get" >&2
    apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  fi
  if [ ${#wanted[@]} -gt 0 ]; then
    echo "flexarm: installing ${wanted[*]} with apt-get (optional: chromium for the browser" \
      "checks of the HTML pages, clang and libomp-dev for a faster build)" >&2
    apt-get install -y -qq --no-install-recommends "${wanted[@]}" >/dev/null ||
      echo "flexarm: could not install ${wanted[*]}; without chromium the browser checks are" \
        "skipped, without clang the build uses c++" >&2
  fi
elif [ ${#missing[@]} -eq 0 ]; then
  echo "flexarm: optional ${wanted[*]} not installed (needs root): without chromium the" \
    "browser checks are skipped, without clang and libomp-dev the build uses c++" >&2
else
  echo "flexarm: missing system packages: ${missing[*]}" >&2
  echo "install them first, e.g.: sudo apt-get install ${missing[*]}" >&2
  exit 1
fi
