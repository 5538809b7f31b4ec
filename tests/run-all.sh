#!/usr/bin/env bash
# Every test of cropdust, with the set-up a fresh machine needs (the README's test command).
# Installs: rustfmt/clippy components, the two ARM targets, QEMU (Debian's qemu-system-arm), the
# firmware's linker and log decoder (flip-link, defmt-print: cargo install), the ARM C compiler
# for the C interface's firmware test (Debian's gcc-arm-none-eabi, capi/run-tests.sh), and the
# Python package's virtual environment (python/run-tests.sh), and the minimum supported Rust
# version's toolchain (rustup).
set -euo pipefail
cd "$(dirname "$0")/.."
# A clean clone builds everything once: incremental compilation's caches would only add work
# to each debug and test build. Set CARGO_INCREMENTAL=1 to keep them.
export CARGO_INCREMENTAL="${CARGO_INCREMENTAL:-0}"

# Each step prints its start time; at the end (or on failure) a table of each step's wall time.
step_names=()
step_starts=()
step() {
  step_names+=("$1")
  step_starts+=("$SECONDS")
  printf '\n=== [+%d s] %s\n' "$SECONDS" "$*"
}
step_times() {
  local i n=${#step_names[@]} end
  printf '\n=== wall time by step (total %d s)\n' "$SECONDS"
  for ((i = 0; i < n; i++)); do
    end=$SECONDS
    ((i + 1 < n)) && end=${step_starts[i + 1]}
    printf '%6d s  %s\n' "$((end - step_starts[i]))" "${step_names[i]%%:*}"
  done
}
trap step_times EXIT

step "set-up"
rustup component add rustfmt clippy >/dev/null 2>&1 || true
rustup target add thumbv7em-none-eabihf thumbv6m-none-eabi
if ! command -v qemu-system-arm >/dev/null 2>&1; then
  if [ "$(id -u)" = 0 ]; then
    apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q qemu-system-arm
  else
    sudo apt-get update -q && sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -q qemu-system-arm
  fi
fi
# The firmware links with flip-link (a stack overflow faults instead of overwriting statics) and
# logs through defmt, decoded on the host by defmt-print (firmware-sim/qemu.sh).
export PATH="$HOME/.cargo/bin:$PATH"
for tool in flip-link defmt-print; do
  command -v "$tool" >/dev/null 2>&1 || cargo install --locked "$tool"
done

step "format and lints"
cargo fmt --all --check
cargo clippy --workspace --all-targets -- -D warnings

step "core cross-builds (Cortex-M4F, Cortex-M0)"
cargo build -p cropdust-core --release --target thumbv7em-none-eabihf
cargo build -p cropdust-core --release --target thumbv6m-none-eabi

step "core features: without default features (no droplets path, no fixed point: the firmware's f32 build, an f32-only user's), with defmt; its docs with warnings denied"
cargo build -p cropdust-core --release --target thumbv7em-none-eabihf --no-default-features
# Without default features the `fixed` crate must not be compiled at all (cargo tree: no build;
# its output kept first, so that `grep -q` cannot cut the pipe under pipefail).
core_tree="$(cargo tree -p cropdust-core --no-default-features -e normal --prefix none)"
if grep -q '^fixed ' <<<"$core_tree"; then
  echo "cropdust-core without default features still depends on fixed" >&2
  exit 1
fi
cargo build -p cropdust-core --release --target thumbv7em-none-eabihf --features defmt
# The unit tests check the f32, f64 and fixed-point types side by side: `fixed` on. One test,
# which runs no simulation: the core built unoptimised (its dependencies keep the test profile's
# levels, so the workspace's tests below reuse those built with the same features, e.g. libm).
CARGO_PROFILE_TEST_OPT_LEVEL=0 \
  cargo test -p cropdust-core --no-default-features --features fixed --lib droplets_feature
RUSTDOCFLAGS="-D warnings" cargo doc -p cropdust-core --no-deps

step "packaging: cargo package of the core and the C interface (licence files, metadata, the packaged crates build)"
# The core and the C interface packaged together (the C interface's path dependency on the core
# resolves to the packaged core), each verified by a debug build of the packaged sources: about
# 40 s from a cold cache. `--allow-dirty`: the step checks the packages, not the working tree,
# so it also passes on uncommitted edits (`cargo publish` itself refuses a dirty tree).
cargo package -p cropdust-core -p cropdust-capi --allow-dirty
for crate in cropdust-core cropdust-capi; do
  files="$(cargo package -p "$crate" --list --allow-dirty 2>/dev/null)"
  for f in LICENSE-MIT LICENSE-APACHE README.md $([ "$crate" = cropdust-core ] && echo MODEL.md); do
    grep -qx "$f" <<<"$files" || { echo "$crate: $f is not in the package" >&2; exit 1; }
  done
done

step "minimum supported Rust version (the workspace's rust-version): the core for the Cortex-M4F with every feature, and the C interface"
# `cargo check` with that toolchain (installed here, minimal profile, about 10 s): what a user
# on the oldest supported compiler builds. Its own target folder, so the stable builds stay.
msrv="$(sed -n 's/^rust-version = "\(.*\)"$/\1/p' Cargo.toml)"
rustup toolchain install "$msrv" --profile minimal
rustup target add --toolchain "$msrv" thumbv7em-none-eabihf
cargo +"$msrv" check -p cropdust-core --all-features --target thumbv7em-none-eabihf --target-dir target/msrv
cargo +"$msrv" check -p cropdust-capi --target-dir target/msrv

step "firmware format and lints (its own workspace)"
(cd firmware-sim && cargo fmt --check \
  && cargo clippy --release -- -D warnings \
  && cargo clippy --release --target thumbv6m-none-eabi -- -D warnings \
  && cargo clippy --release --features netduinoplus2 -- -D warnings \
  && cargo clippy --release --features stack-overflow-selftest -- -D warnings \
  && cargo clippy --release --features stress -- -D warnings \
  && cargo clippy --release --features stress,f32 --target thumbv6m-none-eabi -- -D warnings)

step "firmware under QEMU: mps2-an386 and netduinoplus2 (M4F), M0, f32 and fixed point (5 Hz task's decisions, sizes, instruction counts, soft-float symbols, stack overflow, stress mode, panic paths)"
bash firmware-sim/run.sh

step "host workspace tests (unit, cross-crate, end-to-end, firmware vs host)"
cargo test --workspace

step "C interface: header compile checks, the C test program on the host and cross-compiled for the Cortex-M4F under QEMU, bit for bit against the host (capi/run-tests.sh; installs gcc-arm-none-eabi)"
# Its Rust tests ran in the workspace's tests above; the C programs link that build's staticlib.
bash capi/run-tests.sh --after-workspace-tests

step "Python package: built into a virtual environment, pytest against the CLI (python/run-tests.sh; installs maturin, pytest, numpy when missing)"
# The CLI the tests drive: the one the workspace's tests built (test profile, optimised).
CROPDUST_BIN="$PWD/target/debug/cropdust" bash python/run-tests.sh

step "fuzzing: libFuzzer, each target ${FUZZ_SECONDS:-30} s from the seed corpus (tests/fuzz/run.sh; installs cargo-fuzz)"
bash tests/fuzz/run.sh "${FUZZ_SECONDS:-30}"
