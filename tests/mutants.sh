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
# tests miss counts as missed: that is the point. Results go to mutants.out/<module>/ (missed.txt,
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

# The module's source files, and for eval/timing only their scoring functions (the rest of
# those modules is the integrator and the planner's search, covered by other tests).
filters() {
  case "$1" in
    drag | targets | ga | release) echo "--file core/src/$1.rs" ;;
    eval)
      # eval.rs or eval/ (the module may be a folder): the scoring of a retired parcel and Pi.
      echo "--file core/src/eval.rs --file core/src/eval/*.rs --re fn\\s+(evaluate|score|finish|pi)\\b --re Outcome"
      ;;
    timing) echo "--file core/src/timing.rs --file core/src/timing/*.rs --re fn\\s+(pi|score\\w*)\\b" ;;
    *)
      echo "unknown module $1 (drag, targets, ga, release, eval, timing)" >&2
      exit 2
      ;;
  esac
}

export CARGO_PROFILE_TEST_OPT_LEVEL="${CARGO_PROFILE_TEST_OPT_LEVEL:-1}"
export CARGO_PROFILE_TEST_DEBUG="${CARGO_PROFILE_TEST_DEBUG:-0}"
for m in "${modules[@]}"; do
  f=$(filters "$m")
  out="mutants.out/$m"
  mkdir -p "$out"
  # shellcheck disable=SC2086 # the filters are words
  cargo mutants --package cropdust-core $f \
    --timeout "${MUTANTS_TIMEOUT:-300}" --jobs "${MUTANTS_JOBS:-1}" \
    --output "$out" --no-shuffle \
    --cargo-test-arg=--lib --cargo-test-arg=--tests \
    "${extra[@]}" || true # exit code 2 means some mutants were missed: reported below
  d="$out/mutants.out"
  count() { [ -f "$d/$1.txt" ] && wc -l <"$d/$1.txt" | tr -d ' ' || echo 0; }
  c=$(count caught) ms=$(count missed) t=$(count timeout) u=$(count unviable)
  echo "$m: tried $((c + ms + t + u)), caught $c, missed $ms, timed out $t, unviable $u"
  if [ "$ms" != 0 ]; then
    sed "s/^/  missed: /" "$d/missed.txt"
  fi
done
