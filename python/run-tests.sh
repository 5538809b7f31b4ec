#!/usr/bin/env bash
# Builds the Python package (python/) into a virtual environment and runs its pytest suite
# (python/tests) against the `cropdust` binary. The step of tests/run-all.sh; arguments go to
# pytest. Installs python3-venv (Debian) if venv cannot be made, and maturin, pytest, numpy and
# matplotlib (the package README's landing-map example is a test) into the environment when missing
# (the package index).
#
# Fast on a second run: the extension and the binary are `dev`-profile builds in the workspace's
# target/ (the python crate is a workspace member: one Cargo.lock, shared dependencies), and the
# environment (target/python-venv, or $CROPDUST_VENV) is kept.
#
# `--install-only`: makes the environment and installs the packages, then exits (tests/run-all.sh
# does it in the background at its start: it waits on the network, not on the CPU).
set -euo pipefail
cd "$(dirname "$0")/.."
venv=${CROPDUST_VENV:-target/python-venv}
install_only=0
if [ "${1:-}" = --install-only ]; then install_only=1; shift; fi

if [ ! -x "$venv/bin/python" ]; then
  if ! python3 -m venv "$venv"; then
    rm -rf "$venv"
    if [ "$(id -u)" = 0 ]; then sudo=; else sudo=sudo; fi
    $sudo apt-get update -q && DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q python3-venv
    python3 -m venv "$venv"
  fi
fi
missing=()
for pkg in maturin pytest numpy matplotlib; do
  "$venv/bin/python" -m pip show -q "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing into $venv: ${missing[*]}"
  "$venv/bin/python" -m pip install -q "${missing[@]}"
fi
[ "$install_only" = 1 ] && exit 0

venv=$(cd "$venv" && pwd)
# The binary and the extension in the workspace's `dev` profile, which has the `test` profile's
# settings (optimised, every check: Cargo.toml), in target/debug/ (`maturin --profile test`
# would build a test harness, not an extension). Built alone, the extension's package resolves
# some dependencies' features differently from `cargo test --workspace`, so part of the tree is
# compiled again. With CROPDUST_BIN set (tests/run-all.sh: target/debug/cropdust, which the
# workspace's tests built), the tests run that binary and it is not built here.
if [ -z "${CROPDUST_BIN:-}" ]; then
  cargo build -q -p cropdust-host --bin cropdust
  CROPDUST_BIN="$PWD/target/debug/cropdust"
fi
[ -x "$CROPDUST_BIN" ] || { echo "python/run-tests.sh: CROPDUST_BIN=$CROPDUST_BIN is not an executable" >&2; exit 1; }
# `maturin develop` builds the extension and installs it into the venv.
VIRTUAL_ENV="$venv" "$venv/bin/maturin" develop --profile dev -m python/Cargo.toml

rc=0
CROPDUST_BIN="$CROPDUST_BIN" "$venv/bin/python" -m pytest -q python/tests "$@" || rc=$?
case $rc in
  0) ;;
  5) echo "python/run-tests.sh: pytest collected no tests" >&2; exit 1 ;;
  *) echo "python/run-tests.sh: pytest failed (exit code $rc)" >&2; exit "$rc" ;;
esac
