#!/usr/bin/env bash
# Make the Rust build work on machines whose only registries are PyPI and Debian's.
#
# Where crates.io answers, this does nothing. Where it does not, it installs the Debian
# packages that carry the crates the bindings need (PyO3) and points Cargo at Debian's
# crate directory through $CARGO_HOME/config.toml. Safe to run more than once.
set -euo pipefail

cargo_home="${CARGO_HOME:-$HOME/.cargo}"
registry=/usr/share/cargo/registry

if ! command -v cargo >/dev/null 2>&1; then
  echo "bootstrap: cargo not found; install Rust (https://rustup.rs) and run again" >&2
  exit 1
fi

if timeout 10 python3 -c "import urllib.request; urllib.request.urlopen('https://index.crates.io/config.json', timeout=8)" >/dev/null 2>&1; then
  echo "bootstrap: crates.io reachable, nothing to do"
  exit 0
fi

if [ ! -d "$registry/pyo3-0.17.3" ]; then
  echo "bootstrap: crates.io unreachable; installing PyO3 crates from Debian (librust-pyo3-dev)"
  sudo_cmd=""
  [ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq librust-pyo3-dev >/dev/null
fi

mkdir -p "$cargo_home"
config="$cargo_home/config.toml"
if ! grep -q 'replace-with = "debian-vendored"' "$config" 2>/dev/null; then
  cat >>"$config" <<TOML

# Added by mrlsp-env scripts/bootstrap.sh: crates.io is unreachable here, so crates
# come from Debian's librust-*-dev packages.
[source.crates-io]
replace-with = "debian-vendored"

[source.debian-vendored]
directory = "$registry"
TOML
  echo "bootstrap: Cargo now reads crates from $registry ($config)"
fi
