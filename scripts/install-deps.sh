#!/usr/bin/env bash
# Installs what strata needs to build, test and validate its output on Debian 12.
# Idempotent: packages already present are left as they are. Run as root.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"

packages=(
  build-essential cmake ninja-build pkg-config
  liblua5.4-dev lua5.4
  libopenvdb-dev libboost-iostreams-dev libtbb-dev
  libembree-dev libosd-dev libopenmesh-dev libpng-dev
)
# Node.js runs the glTF validator in the tests; any node with npm will do (a
# machine may already have one that is not Debian's, whose npm would clash).
command -v npm >/dev/null 2>&1 || packages+=(nodejs npm)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "install-deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends -o DPkg::Lock::Timeout=300 "${missing[@]}"
fi

# Khronos' glTF validator, used by the tests (tools/package.json pins it).
if [ ! -d "$here/tools/node_modules/gltf-validator" ]; then
  echo "install-deps: installing gltf-validator (npm)"
  (cd "$here/tools" && npm install --no-audit --no-fund --silent)
fi
