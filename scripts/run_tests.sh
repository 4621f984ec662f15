#!/usr/bin/env bash
# The body of `make test`: lint, then every test, each phase timed. Extra arguments go
# to pytest (PYTEST_ARGS in make).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh

phase() {
  local name=$1; shift
  local start=$SECONDS status=0
  echo "=== $name"
  "$@" || status=$?
  if [ "$status" -ne 0 ]; then
    echo "=== $name FAILED after $((SECONDS - start)) s (exit $status)"
    exit "$status"
  fi
  echo "=== $name took $((SECONDS - start)) s"
}

phase "lint (ruff, mypy)" make --no-print-directory lint
phase "unit tests" pytest test/unit "$@"
phase "fuzz seed sets (every parser; the long runs: --run-slow, bench/bench_fuzz.py)" pytest test/fuzz "$@"
phase "integration tests (real nodes over DDS)" pytest test/integration "$@"
