#!/usr/bin/env bash
# Builds and runs the release-timing firmware on both QEMU boards, prints its report and its
# flash/RAM sizes, and checks them against the checked-in files:
#   firmware-sim/expected-decision.txt  the decision lines (bit patterns), the same on both boards
#   firmware-sim/m4f.size, m0.size      llvm-size figures; a growth of more than 10 % fails
# and the same for the fixed-point build (cargo feature `fixed`, planner in cropdust_core::fixed::Fx):
#   firmware-sim/expected-decision-fixed.txt, m4f-fixed.size, m0-fixed.size
# and, per board, the stress build's tally (feature `stress`, issue 7) and the panic paths the
# release ELF links (firmware-sim/panics.sh: symbol and call-site count):
#   firmware-sim/expected-stress-<board>.txt, panics-<board>.txt
#
# Real type per board (issue 6), measured with this script (guest instructions per decision):
#   M0:  f32 (software) 143.3 M, fixed point I32F32 84.6 M (-41 %)  -> default on the M0: fixed
#   M4F: f32 (FPU) 6.57 M, fixed point I32F32 38.1 M (5.8x)        -> default on the M4F: f32
# Fixed point raises the planner's static RAM from 26.8 to 43.2 KB (64-bit reals), within the
# boards' 64 KB. On the M0 every f32 operation is a software routine, while fixed-point adds and
# compares are a few integer instructions and a multiply is four 16 x 16-bit MULS products per
# 32-bit partial product; on the M4F a hardware f32 operation is one instruction. The M0 ELF of
# the fixed build contains no soft-float routine (llvm-nm: no __aeabi_f*, __aeabi_d*). Both
# types give the same decision to 6 decimals (different bits; each is checked bit for bit
# against the host core in the same type by tests/firmware.rs).
#
# Stress build (issue 7, src/stress.rs and src/stress_cases.rs): 1000 seeded random and
# malformed passes (200 on the M0 in software f32) through the same decision; every result must
# be a typed Error or finite with Pi in [0, w1 + w2] and 0 <= T_i <= T_f <= T, and the tally
# (counts per outcome and Error variant, FNV digest of every result's bits) must match the
# checked-in file; tests/firmware.rs checks the same tally against the host core. Measured with
# this script: 1.08 G guest instructions on the M4F (f32), 3.7 G (fixed), 8.3 G on the M0
# (fixed), 4.8 G for 200 on the M0 (f32); 8-20 s of QEMU each.
# Panic paths: firmware-sim/panics.sh lists the panic symbols each release ELF links with their
# call-site counts (`--sites` names the source lines); a new one fails against panics-<board>.txt.
#
# Usage: firmware-sim/run.sh [--update]   (--update rewrites the checked-in files)
# Installs what is missing: the two rustup targets, qemu-system-arm, llvm-size (needs root for apt).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
update=0
[[ "${1:-}" == "--update" ]] && update=1

# ---- tools -------------------------------------------------------------------------------------
installed="$(rustup target list --installed)"
for t in thumbv7em-none-eabihf thumbv6m-none-eabi; do
  if ! grep -qx "$t" <<<"$installed"; then
    echo "run.sh: installing rust target $t"
    rustup target add "$t"
  fi
done
apt_updated=0
need_apt() { # package
  if [[ $apt_updated == 0 ]]; then apt-get update -qq; apt_updated=1; fi
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$1" >/dev/null
}
command -v qemu-system-arm >/dev/null || { echo "run.sh: installing qemu-system-arm"; need_apt qemu-system-arm; }
size_tool="$(command -v llvm-size || ls /usr/bin/llvm-size-* 2>/dev/null | head -1 || true)"
if [[ -z "$size_tool" ]]; then echo "run.sh: installing llvm"; need_apt llvm; size_tool="$(command -v llvm-size)"; fi

# ---- build, run, measure ------------------------------------------------------------------------
cd "$here"   # .cargo/config.toml (target, runner) is read from the current directory
# A global RUSTFLAGS would replace the config's link flags (-Tlink.x).
unset RUSTFLAGS CARGO_ENCODED_RUSTFLAGS CARGO_BUILD_TARGET
status=0
# The QEMU command lines of .cargo/config.toml's runners (the stress runs call QEMU directly,
# under their own timeout).
qemu_args=(-icount shift=0 -semihosting-config enable=on,target=native -nographic -monitor none -serial none)
m4f_machine="-machine mps2-an386 -cpu cortex-m4"
m0_machine="-machine lm3s6965evb -cpu cortex-m0"
declare -A name=([thumbv7em-none-eabihf]=m4f [thumbv6m-none-eabi]=m0)
# target:features:suffix. The M0's default build is fixed point (build.rs), its f32 build needs
# the feature `f32`; the M4F's default is f32. Each feature set has its own target directory (the
# ones tests/firmware.rs uses), so that the builds do not evict each other.
for variant in thumbv7em-none-eabihf:: thumbv6m-none-eabi:f32: thumbv7em-none-eabihf:fixed:-fixed thumbv6m-none-eabi::-fixed; do
  IFS=: read -r target feat suffix <<<"$variant"
  feature=""; tdir="target"
  if [[ -n $feat ]]; then feature="--features=$feat"; tdir="target/$feat"; fi
  board="${name[$target]}$suffix"
  expected="expected-decision$suffix.txt"
  echo "== firmware $board ($target${feature:+ $feature})"
  CARGO_TARGET_DIR="$tdir" cargo build --release --target "$target" --quiet $feature
  elf="$tdir/$target/release/cropdust-firmware"
  out="$(mktemp)"
  set +e
  CARGO_TARGET_DIR="$tdir" cargo run --release --target "$target" --quiet $feature >"$out" 2>&1
  rc=$?
  set -e
  cat "$out"
  if [[ $rc != 0 ]]; then
    echo "run.sh: FAIL: firmware $board exited with code $rc"; status=1
  fi
  grep -E '^(decision|pi):' "$out" >"$out.decision" || true
  if [[ $update == 1 && $board == m4f* ]]; then cp "$out.decision" "$expected"; fi
  if ! diff -u "$expected" "$out.decision"; then
    echo "run.sh: FAIL: $board decision differs from firmware-sim/$expected"; status=1
  fi

  # Sizes: flash = .vector_table + .text + .rodata + .data (its load image); static RAM = .data
  # + .bss + .uninit; the stack comes on top (its high-water mark is printed by the firmware).
  read -r text data bss < <("$size_tool" -B "$elf" | awk 'NR==2 {print $1, $2, $3}')
  flash=$((text + data))
  ram=$((data + bss))
  stack="$(sed -n 's/^stack high-water: \([0-9]*\) bytes/\1/p' "$out")"
  insns="$(sed -n 's/^guest instructions per decision: \([0-9]*\).*/\1/p' "$out")"
  setup="$(sed -n 's/^guest instructions per decision: .*once: \([0-9]*\))/\1/p' "$out")"
  echo "size $board: flash ${flash} B, static RAM ${ram} B, stack high-water ${stack:-?} B, RAM total $((ram + ${stack:-0})) B"
  new="flash $flash
static_ram $ram
stack_high_water ${stack:-0}
decision_instructions ${insns:-0}
setup_instructions ${setup:-0}"
  if [[ $update == 1 ]]; then
    echo "$new" >"$board.size"
  elif [[ -f "$board.size" ]]; then
    while read -r key old; do
      cur="$(awk -v k="$key" '$1 == k {print $2}' <<<"$new")"
      if (( cur * 10 > old * 11 )); then
        echo "run.sh: FAIL: $board $key grew from $old to $cur (> 10 %); rerun with --update if intended"
        status=1
      elif [[ "$cur" != "$old" ]]; then
        echo "run.sh: note: $board $key $old -> $cur (checked-in firmware-sim/$board.size)"
      fi
    done <"$board.size"
  else
    echo "run.sh: FAIL: firmware-sim/$board.size missing (run with --update)"; status=1
  fi
  if [[ $board == m4f ]]; then
    verdict() { if (( $1 <= $2 )); then echo met; else echo MISSED; fi; }
    echo "goals m4f: decision ${insns:-?} <= 8400000 instructions: $(verdict "${insns:-99999999}" 8400000);" \
      "flash $flash <= 131072 B: $(verdict "$flash" 131072);" \
      "RAM $((ram + ${stack:-0})) <= 65536 B: $(verdict "$((ram + ${stack:-0}))" 65536)"
  fi
  rm -f "$out" "$out.decision"

  # Panic paths (issue 7): the panic symbols the release ELF links and their call sites
  # (firmware-sim/panics.sh), against firmware-sim/panics-<board>.txt. A new symbol or more call
  # sites fails; `panics.sh --sites <elf>` names each site's source line.
  plist="panics-$board.txt"
  pcur="$(bash panics.sh "$elf")"
  if [[ $update == 1 ]]; then echo "$pcur" >"$plist"; fi
  echo "panics $board: $(grep -c . <<<"$pcur" || true) symbols, $(awk '{s += $NF} END {print s + 0}' <<<"$pcur") call sites"
  if [[ ! -f "$plist" ]]; then
    echo "run.sh: FAIL: firmware-sim/$plist missing (run with --update)"; status=1
  else
    while read -r sym n; do
      [[ -z $sym ]] && continue
      old="$(awk -v s="$sym" '$1 == s {print $2}' "$plist")"
      if [[ -z $old ]]; then
        echo "run.sh: FAIL: $board links a new panic path: $sym ($n call sites; panics.sh --sites $elf)"; status=1
      elif (( n > old )); then
        echo "run.sh: FAIL: $board: $sym has $n call sites, $old in firmware-sim/$plist (panics.sh --sites $elf)"; status=1
      elif (( n < old )); then
        echo "run.sh: note: $board: $sym call sites $old -> $n (update firmware-sim/$plist)"
      fi
    done <<<"$pcur"
    while read -r sym _; do
      [[ -z $sym ]] && continue
      if ! grep -q "^$sym " <<<"$pcur"; then
        echo "run.sh: note: $board no longer links $sym (update firmware-sim/$plist)"
      fi
    done <"$plist"
  fi

  # The stress build (feature `stress`, issue 7): random and malformed passes through the same
  # decision; fails on a panic or a contract violation (the firmware exits non-zero) and on a
  # tally that differs from firmware-sim/expected-stress-<board>.txt (deterministic under
  # `-icount shift=0`; tests/firmware.rs checks the same tally against the host core).
  sfeat="stress${feat:+,$feat}"; sdir="target/${sfeat//,/-}"
  echo "== stress $board ($target --features=$sfeat)"
  CARGO_TARGET_DIR="$sdir" cargo build --release --target "$target" --quiet --features="$sfeat"
  sout="$(mktemp)"
  start=$SECONDS
  set +e
  timeout 120 qemu-system-arm "${qemu_args[@]}" $( [[ $target == thumbv6m* ]] && echo "$m0_machine" || echo "$m4f_machine" ) \
    -kernel "$sdir/$target/release/cropdust-firmware" >"$sout" 2>&1
  rc=$?
  set -e
  grep -v '^Timer with period zero' "$sout" || true
  echo "stress $board: QEMU wall time $((SECONDS - start)) s"
  if [[ $rc != 0 ]]; then
    echo "run.sh: FAIL: stress $board exited with code $rc (a panic, a violation or the timeout)"; status=1
  fi
  grep '^stress:' "$sout" >"$sout.tally" || true
  sexp="expected-stress-$board.txt"
  if [[ $update == 1 && $rc == 0 ]]; then cp "$sout.tally" "$sexp"; fi
  if ! diff -u "$sexp" "$sout.tally"; then
    echo "run.sh: FAIL: stress $board tally differs from firmware-sim/$sexp"; status=1
  fi
  rm -f "$sout" "$sout.tally"
done
exit $status
