#!/usr/bin/env bash
# Installs tagnav's build and test dependencies from Debian 12 packages. Idempotent: packages
# already present are not reinstalled, and apt is not touched at all when nothing is missing.
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libgeographiclib-dev libcli11-dev libyaml-cpp-dev libnanoflann-dev
  libgtest-dev libgmock-dev libbenchmark-dev nlohmann-json3-dev
  clang-format gnuplot-nox ccache
  python3-dev pybind11-dev python3-numpy python3-pytest python3-matplotlib
)
# Extras for CI: --with-browser (headless Chromium for the report check), --with-fuzz (clang and
# its sanitizer/libFuzzer runtime for fuzz/).
for extra in "$@"; do
  case "$extra" in
    --with-browser) packages+=(chromium) ;;
    --with-fuzz) packages+=(clang-14 libclang-rt-14-dev) ;;
    *) echo "install-deps: unknown option $extra (known: --with-browser, --with-fuzz)" >&2; exit 2 ;;
  esac
done
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# Node.js and npm only when the machine has none (the report's plotly.js comes from npm).
command -v npm >/dev/null 2>&1 || missing+=(nodejs npm)
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
if [ ${#missing[@]} -gt 0 ]; then
  echo "install-deps: installing ${missing[*]}" >&2
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi

# Front-end assets inlined into reports at build time (versions pinned in web/package-lock.json).
here="$(cd "$(dirname "$0")/.." && pwd)"
if [ ! -f "$here/web/node_modules/plotly.js-dist-min/plotly.min.js" ] || [ ! -d "$here/web/node_modules/playwright-core" ]; then
  echo "install-deps: npm ci in web/" >&2
  (cd "$here/web" && npm ci --no-audit --no-fund --loglevel=error >&2)
fi
