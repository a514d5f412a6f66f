#!/usr/bin/env bash
# Installs every Debian 12 package d2delta needs to build, test and run.
# Idempotent: packages already present are skipped, so a second run is quick.
# Usage: sudo ./scripts/install-deps.sh   (as root on Debian 12)
set -euo pipefail

packages=(
  # Build (mold: a linker several times faster than GNU ld for our test
  # binaries; scripts/common.sh uses it when present)
  build-essential cmake pkg-config git mold
  # Compiler cache: the container's build stage reuses the host build's
  # objects (scripts/common.sh, docs/dev/testing.md)
  ccache
  # Core and server libraries
  libabsl-dev libeigen3-dev libceres-dev
  libgrpc++-dev libprotobuf-dev protobuf-compiler protobuf-compiler-grpc grpc-proto
  libyaml-cpp-dev libjsoncpp-dev libcli11-dev
  # TLS, token hashing (OpenSSL), the /metrics endpoint (cpp-httplib), and
  # the certificates the security tests make (openssl)
  libssl-dev libcpp-httplib-dev openssl
  # Modbus backend (TCP/RTU) and its RTU tests over a pty pair
  libmodbus-dev socat
  # google/rpc/{status,error_details}.proto (plain proto3 copies; Debian ships
  # no other package with them)
  golang-github-gogo-googleapis-dev
  # Tests, benchmarks, lint
  libgtest-dev libgmock-dev libbenchmark-dev clang-format
  # Python client and its tests
  python3 python3-grpcio python3-protobuf python3-numpy python3-pytest python3-grpc-tools
  python3-matplotlib
  # Baseline of the calibration benchmark (bench/scipy_calibration.py)
  python3-scipy
  python3-pip python3-setuptools python3-wheel python3-venv
  # Typed Python: .pyi for the generated modules (protoc-gen-mypy,
  # protoc-gen-mypy_grpc; protoc 3.21's own --pyi_out does not pass mypy),
  # and mypy --strict over the package and its examples (scripts/test.sh)
  mypy-protobuf mypy python3-typeshed
  # Rendering the workspace SVG in tests
  librsvg2-bin
  # Driving the interactive `d2ctl jog` through a pseudo-terminal in tests
  tmux
  # The docs test (scripts/docs_test.py): the pages' HTTP examples use curl;
  # its private network namespace needs `ip` to bring lo up (unshare is
  # util-linux, which every Debian has)
  curl iproute2
  # The web HMI's real-browser test (tests/web: playwright-core drives
  # Debian's Chromium; npm downloads no browser)
  chromium
)

# Node.js and npm (JavaScript example, buf lint). A machine may already carry a
# Node.js build of its own that bundles npm and conflicts with Debian's npm
# package, so Debian's are only added when the commands are missing.
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  packages+=(nodejs npm)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep 'install ok installed' >/dev/null; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

if [ "$(id -u)" -ne 0 ]; then
  echo "install-deps: missing packages: ${missing[*]}" >&2
  echo "install-deps: run as root (or with sudo) to install them" >&2
  exit 1
fi

echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
