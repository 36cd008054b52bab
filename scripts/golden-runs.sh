#!/usr/bin/env bash
# Regenerates the golden fixtures of orchestrator/tests/golden.rs: runs the paper scenario,
# scenarios/second.toml, a 90-agent swarm and an SSP round trip of the paper, and writes
# each run's results.csv SHA-256 and its metrics.json without wall-time fields to the
# fixture folder. Run it only when a change of results is intended, and say why in the
# commit that changes the fixtures.
#
# usage: scripts/golden-runs.sh [ORCHESTRATOR_BINARY] [FIXTURE_DIR]   (from anywhere)
#   defaults: target/release/orchestrator, orchestrator/tests/fixtures/golden
set -euo pipefail
cd "$(dirname "$0")/.."
O=${1:-target/release/orchestrator}
F=${2:-orchestrator/tests/fixtures/golden}
[ -x "$O" ] || { echo "no orchestrator binary at $O: run cargo build --release --workspace first" >&2; exit 2; }
D=$(mktemp -d)
trap 'rm -rf "$D"' EXIT
"$O" run --out "$D/paper" --no-plots -q
"$O" run scenarios/second.toml --out "$D/second" --no-plots -q
"$O" scenario swarm --uavs 50 --ugvs 40 --degree 2 --stop 16 --out "$D/swarm90.toml" -q
"$O" run "$D/swarm90.toml" --out "$D/swarm90" --no-plots -q
"$O" export-ssp --out "$D/paper.ssp" -q
"$O" run "$D/paper.ssp" --out "$D/ssp" --no-plots -q
mkdir -p "$F"
for r in paper second swarm90 ssp; do
  python3 - "$D/$r/metrics.json" > "$F/$r.metrics.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
def strip(o):
    if isinstance(o, dict):
        return {k: strip(v) for k, v in o.items() if 'wall' not in k and 'real_time' not in k}
    if isinstance(o, list):
        return [strip(v) for v in o]
    return o
print(json.dumps(strip(m), indent=1, sort_keys=True))
PY
  sha256sum "$D/$r/results.csv" | cut -d' ' -f1 > "$F/$r.results.sha256"
done
echo "wrote $F/{paper,second,swarm90,ssp}.{results.sha256,metrics.json}"
