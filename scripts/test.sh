#!/usr/bin/env bash
# The whole test suite: Rust (unit, integration, C-ABI, orchestrator) and the fmpy
# cross-validation in a project-local virtual environment.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/ensure-deps.sh
tests/setup_venv.sh
# The FMU shared libraries and the orchestrator binary are used by the tests.
cargo build --release --workspace
cargo test --release --workspace
.venv/bin/python -m pytest -q tests
# The C-ABI tests and a short fuzzing run under valgrind memcheck.
scripts/valgrind.sh
