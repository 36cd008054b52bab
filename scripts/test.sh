#!/usr/bin/env bash
# The whole test suite: Rust (unit, integration, C-ABI, orchestrator) and the fmpy
# cross-validation in a project-local virtual environment. Each phase prints its duration,
# so that a CI log shows where the minutes went.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
phase() {
  local t=$(date +%s)
  "$@"
  echo "test.sh: '$*' took $(($(date +%s) - t)) s ($(($(date +%s) - start)) s in all)" >&2
}
phase scripts/ensure-deps.sh
phase tests/setup_venv.sh
# The FMU shared libraries and the orchestrator binary are used by the tests.
phase cargo build --release --workspace
phase cargo test --release --workspace
phase .venv/bin/python -m pytest -q tests
# The C-ABI tests and a short fuzzing run under valgrind memcheck.
phase scripts/valgrind.sh
