#!/usr/bin/env bash
# The C interface's tests, end to end (capi/README.md):
#   1. cargo test -p cropdust-capi: the header is cbindgen's output, the C program tests/c/drive.c
#      (compiled with cc against the host staticlib) gives the core's decisions bit for bit and
#      passes every status check, the unit tests;
#   2. the header compiles as C99 (cc) and C++17 (c++) with -Wall -Wextra -Werror -pedantic;
#   3. the same C program cross-compiled with arm-none-eabi-gcc for the Cortex-M4F, linked
#      against the staticlib built for thumbv7em-none-eabihf, run under QEMU mps2-an386: its
#      inputs and commands must equal the host's bit for bit, its status checks must pass;
#   4. the interface alone (tests/c/m4f/minimal.c) on the M4F: flash, RAM, stack reported.
# Installs gcc-arm-none-eabi, newlib and qemu-system-arm when missing (apt-get, as root or with
# sudo). Exits non-zero on any failure or difference.
#
# `--after-workspace-tests` (tests/run-all.sh, after `cargo test --workspace`): step 1 has run
# as part of the workspace's tests, so it is skipped, and the host C program links the staticlib
# that build left in target/debug/deps/ (the one tests/c_program.rs links) instead of building
# the crate again alone (alone, cargo resolves the core's features differently and rebuilds it:
# about 2 minutes).
set -euo pipefail

after_workspace=0
case "${1:-}" in
    --after-workspace-tests) after_workspace=1 ;;
    "") ;;
    *)
        echo "capi/run-tests.sh: unknown argument $1 (only --after-workspace-tests)" >&2
        exit 2
        ;;
esac

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
target="${CARGO_TARGET_DIR:-$root/target}"
out="$target/capi-tests"
mkdir -p "$out"
cd "$root"

fail() {
    echo "capi/run-tests.sh: $*" >&2
    exit 1
}

apt_install() {
    local sudo=""
    if [ "$(id -u)" != 0 ]; then
        command -v sudo >/dev/null || fail "need root or sudo to install $*"
        sudo="sudo"
    fi
    echo "capi/run-tests.sh: installing $*"
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "$@" >/dev/null
}

missing=()
command -v arm-none-eabi-gcc >/dev/null || missing+=(gcc-arm-none-eabi)
if ! command -v arm-none-eabi-gcc >/dev/null ||
    [ "$(arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 \
        -print-file-name=librdimon.a)" = librdimon.a ]; then
    missing+=(libnewlib-arm-none-eabi)
fi
command -v qemu-system-arm >/dev/null || missing+=(qemu-system-arm)
command -v cc >/dev/null || missing+=(gcc)
command -v c++ >/dev/null || missing+=(g++)
if [ "${#missing[@]}" -gt 0 ]; then
    apt_install "${missing[@]}"
fi
if command -v rustup >/dev/null &&
    ! rustup target list --installed | grep -qx thumbv7em-none-eabihf; then
    rustup target add thumbv7em-none-eabihf
fi

# 1. The Rust side: header up to date, C program against the core, unit tests.
if [ "$after_workspace" = 0 ]; then
    nice -n 10 cargo test -p cropdust-capi
fi

# 2. The header in C99 and C++17.
strict=(-Wall -Wextra -Werror -pedantic -I "$here/include")
cc -std=c99 "${strict[@]}" -c "$here/tests/c/header_check.c" -o "$out/header_check.o"
c++ -x c++ -std=c++17 "${strict[@]}" -c "$here/tests/c/header_check.c" -o "$out/header_check_cpp.o"
echo "header: compiles as C99 (cc) and C++17 (c++) with -Wall -Wextra -Werror -pedantic"

# 3. The host's output, then the M4F's.
# The host library in the `test` profile (target/debug/), sharing `cargo test`'s build.
if [ "$after_workspace" = 0 ]; then
    nice -n 10 cargo build -p cropdust-capi --profile test
    lib_host="$target/debug/libcropdust_capi.a"
else
    # The newest staticlib of the workspace's test build (cargo names it by hash in deps/).
    lib_host="$(ls -t "$target"/debug/deps/libcropdust_capi-*.a 2>/dev/null | head -1 || true)"
    [ -n "$lib_host" ] || fail "no target/debug/deps/libcropdust_capi-*.a: run cargo test --workspace first"
fi
cc -std=c99 -O2 "${strict[@]}" "$here/tests/c/drive.c" "$lib_host" \
    -o "$out/drive-host" -lgcc_s -lutil -lrt -lpthread -lm -ldl -lc
"$out/drive-host" >"$out/drive-host.out" || fail "the host C program failed: $out/drive-host.out"

nice -n 10 cargo build -p cropdust-capi --release --target thumbv7em-none-eabihf
lib_m4f="$target/thumbv7em-none-eabihf/release/libcropdust_capi.a"
m4f=(-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -O2 -ffunction-sections
    -fdata-sections -T "$here/tests/c/m4f/mps2-an386.ld" -nostartfiles -Wl,--gc-sections
    -Wl,-z,noexecstack)
# binutils' LTO plugin may not read rustc's embedded LLVM bitcode; it falls back to the machine
# code beside it, with a "bfd plugin" notice that is filtered out here.
quiet() { "$@" 2> >(grep -v "bfd plugin" >&2); }
quiet arm-none-eabi-gcc -std=c99 "${strict[@]}" "${m4f[@]}" -DCROPDUST_NEWLIB -DCROPDUST_DRIVE_CLOCK \
    --specs=rdimon.specs "$here/tests/c/drive.c" "$here/tests/c/m4f/startup.c" "$lib_m4f" \
    -Wl,-Map="$out/drive-m4f.map" -o "$out/drive-m4f.elf"
quiet arm-none-eabi-gcc -std=c99 "${strict[@]}" "${m4f[@]}" -nostdlib \
    "$here/tests/c/m4f/minimal.c" "$here/tests/c/m4f/startup.c" "$lib_m4f" -lgcc \
    -Wl,-Map="$out/minimal-m4f.map" -o "$out/minimal-m4f.elf"

qemu() {
    timeout 120 qemu-system-arm -M mps2-an386 -nographic -semihosting-config enable=on,target=native \
        -icount shift=0 -kernel "$1"
}
qemu "$out/drive-m4f.elf" >"$out/drive-m4f.out" 2>&1 ||
    fail "the M4F C program failed under QEMU: $out/drive-m4f.out"
qemu "$out/minimal-m4f.elf" >"$out/minimal-m4f.out" 2>&1 ||
    fail "the M4F minimal program failed under QEMU: $out/minimal-m4f.out"

compared() { grep -E '^(input|config|work|plan) ' "$1"; }
for f in drive-host.out drive-m4f.out; do
    grep -qx "END" "$out/$f" || fail "$f: no END line"
    grep -Eq '^status checks: [0-9]+ passed, 0 failed$' "$out/$f" || fail "$f: status checks failed"
done
if ! diff <(compared "$out/drive-host.out") <(compared "$out/drive-m4f.out") >"$out/diff.txt"; then
    cat "$out/diff.txt" >&2
    fail "the M4F's commands differ from the host's"
fi
lines=$(compared "$out/drive-host.out" | wc -l)
plans=$(grep -c '^plan ' "$out/drive-host.out")
[ "$plans" -ge 4 ] || fail "only $plans plans printed"
echo "m4f: $lines input/config/work/plan lines ($plans plans) equal to the host's, bit for bit"
grep -E '^status checks:' "$out/drive-m4f.out" | sed 's/^/m4f: /'
grep -E '^cost ' "$out/drive-m4f.out" | sed 's/^/m4f: /'

# A panic path left in an image would show as core's panicking functions or the handler.
for elf in drive-m4f.elf minimal-m4f.elf; do
    n=$(arm-none-eabi-nm "$out/$elf" | grep -ci "panic" || true)
    [ "$n" = 0 ] || fail "$elf: $n panic symbols linked"
done
echo "m4f: no panic path linked (no panic symbol in either image)"

# 4. Sizes: flash = text + data, static RAM = data + bss.
report() {
    local name=$1 elf=$2 run=$3
    read -r text data bss _ < <(arm-none-eabi-size "$elf" | tail -1)
    local stack
    stack=$(sed -n 's/^m4f: stack_high_water=\([0-9]*\) bytes.*/\1/p' "$run")
    echo "m4f $name: flash $((text + data)) bytes (text $text, data $data), static RAM" \
        "$((data + bss)) bytes (data $data, bss $bss), stack high-water $stack bytes"
}
report "interface alone (minimal.c, no C library)" "$out/minimal-m4f.elf" "$out/minimal-m4f.out"
report "test program (drive.c, newlib printf)" "$out/drive-m4f.elf" "$out/drive-m4f.out"
echo "capi/run-tests.sh: all passed"
