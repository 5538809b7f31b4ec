#!/usr/bin/env bash
# Mutation testing of the core's scoring and physics (a report, not part of CI: it is long).
#
#   bash tests/mutants.sh [MODULE...] [-- EXTRA cargo-mutants ARGS]
#
# Runs cargo-mutants (installed with `cargo install --locked cargo-mutants` when missing) over
# one module at a time of cropdust-core: drag, targets, ga, release, eval (scoring), timing
# (scoring), in that order unless modules are named. Each mutant is tested by the core's own
# tests only (`cargo test -p cropdust-core --lib --tests`: unit tests and core/tests/*, no
# doc tests, no host crosscheck), so a mutant the host's crosscheck would catch but the core's
# tests miss counts as missed: that is the point. Results go to
# target/mutants/<module>/mutants.out/ (missed.txt,
# caught.txt, timeout.txt, unviable.txt) and one summary line per module is printed:
#   <module>: tried N, caught C, missed M, timed out T, unviable U
#
# Environment: MUTANTS_TIMEOUT (s per mutant's tests, default 300), MUTANTS_JOBS (default 1).
# The test profile is lightened for the run (opt-level 1, no debug info) through Cargo's
# environment overrides; the tests are the same.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! cargo mutants --version >/dev/null 2>&1; then
  echo "installing cargo-mutants" >&2
  cargo install --locked cargo-mutants
fi

modules=()
extra=()
while [ $# -gt 0 ]; do
  if [ "$1" = "--" ]; then
    shift
    extra=("$@")
    break
  fi
  modules+=("$1")
  shift
done
[ ${#modules[@]} -gt 0 ] || modules=(drag targets ga release eval timing)

# The module's source files (`--file`), and for eval and timing only their scoring functions
# (`--re` on the mutant's name, "... in Type::function"): the rest of those modules is the
# integrator and the planner's search, covered by other tests. The folder forms (eval/, timing/)
# are for when those modules are split into folders.
filters() {
  case "$1" in
    drag | targets | ga | release) f=(--file "core/src/$1.rs") ;;
    eval) f=(--file core/src/eval.rs --file 'core/src/eval/*.rs'
      --re 'Evaluator<.*>::(evaluate|score|finish)$') ;;
    timing) f=(--file core/src/timing.rs --file 'core/src/timing/*.rs' --re '::(pi|score[a-z_]*)$') ;;
    *)
      echo "unknown module $1 (drag, targets, ga, release, eval, timing)" >&2
      exit 2
      ;;
  esac
}

export CARGO_PROFILE_TEST_OPT_LEVEL="${CARGO_PROFILE_TEST_OPT_LEVEL:-1}"
export CARGO_PROFILE_TEST_DEBUG="${CARGO_PROFILE_TEST_DEBUG:-0}"
for m in "${modules[@]}"; do
  filters "$m"
  out="target/mutants/$m"
  mkdir -p "$out"
  cargo mutants --package cropdust-core "${f[@]}" \
    --timeout "${MUTANTS_TIMEOUT:-300}" --jobs "${MUTANTS_JOBS:-1}" \
    --output "$out" \
    --cargo-test-arg=--lib --cargo-test-arg=--tests \
    ${extra[@]+"${extra[@]}"} && rc=0 || rc=$?
  # 2: some mutants missed, 3: some timed out (both reported below); anything else is a failure.
  case $rc in 0 | 2 | 3) ;; *)
    echo "cargo mutants failed on $m (exit code $rc); see $out" >&2
    exit 1
    ;;
  esac
  d="$out/mutants.out"
  count() { [ -f "$d/$1.txt" ] && wc -l <"$d/$1.txt" | tr -d ' ' || echo 0; }
  c=$(count caught) ms=$(count missed) t=$(count timeout) u=$(count unviable)
  echo "$m: tried $((c + ms + t + u)), caught $c, missed $ms, timed out $t, unviable $u"
  if [ "$ms" != 0 ]; then
    sed "s/^/  missed: /" "$d/missed.txt"
  fi
done
