#!/usr/bin/env bash
# Builds everything and runs the seed paper's scenario end to end:
# out/paper/results.csv, metrics.json, the figures and report.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/ensure-deps.sh
cargo build --release --workspace
target/release/orchestrator run --out out/paper "$@"
