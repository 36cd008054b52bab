#!/usr/bin/env bash
# Memory-safety check of the FMUs' C ABI: runs the test binaries of tests/abi (abi.rs, the
# C-ABI suite, container.rs, the container FMU's own tests, fuzz.rs, the call-sequence
# fuzzer, fmi3.rs, the FMI 3.0 exports libuav_fmi3.so, libugv_fmi3.so and
# libnetwork_fmi3.so: about 10 s under memcheck, and fuzz3.rs, their call-sequence fuzzer:
# FUZZ3_SEQUENCES sequences per FMU) under valgrind memcheck, for libuav.so,
# libugv.so, libnetwork.so and
# libcontainer.so (the paper scenario exported with `orchestrator export-fmu`, whose
# instances load fresh copies of the three inner FMUs at each initialization and unload them
# when freed: a heap block that only an unloaded library's statics pointed to shows up as
# "definitely lost"). The run fails
# on any invalid read or write, use of uninitialised memory, invalid free, or definitely
# lost block (every instance is freed with fmi2FreeInstance, often with FMU states still
# allocated, so a leak there shows up as "definitely lost"). The fuzzer sets every
# parameter, the agents' law, actuator-fault and rho_reinit parameters included, to valid,
# out-of-range and non-finite values; abi.rs round-trips the state of faulted agents whose
# bounds have been re-initialised.
#
#   scripts/valgrind.sh                 # the whole suite, 500 fuzz sequences per agent FMU,
#                                       # 3 for the container, 80 fuzz3 sequences per FMI 3.0 FMU
#   VALGRIND_FUZZ_SEQUENCES=2000 VALGRIND_FUZZ_CONTAINER_SEQUENCES=20 scripts/valgrind.sh
#   VALGRIND_FUZZ3_SEQUENCES=2000 scripts/valgrind.sh fuzz3_
#   scripts/valgrind.sh fuzz_network    # extra arguments go to the test binaries (a filter)
#
# The container is slow under memcheck: each initialization imports the SSP and loads and
# instantiates ten inner FMUs (some 40 ms natively, 1 to 2 s under valgrind), so its fuzzer
# runs 3 sequences here (some 40 s; 500 for the agents take less), container.rs about
# 70 s, and abi.rs leaves it to those two. Installs valgrind when it is missing
# (Debian/Ubuntu, as root or with sudo). Takes about four minutes on two cores (measured: 234 s
# under memcheck, of which fuzz3 19 s), after the build.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v valgrind >/dev/null 2>&1; then
  echo "installing valgrind" >&2
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq valgrind >/dev/null
fi

# The cdylibs under test (cargo test does not build them) and the test executables. Built
# for the whole workspace, as scripts/test.sh has just done: a subset (-p ...) would unify
# the dependencies' features differently and compile a second copy of them.
cargo build --release --workspace
mapfile -t bins < <(
  cargo test --release --workspace --no-run --message-format=json 2>/dev/null |
    python3 -c '
import json, sys
for line in sys.stdin:
    try:
        m = json.loads(line)
    except ValueError:
        continue
    if (m.get("reason") == "compiler-artifact" and m.get("executable") and m["target"]["kind"] == ["test"]
            and "#abi-tests@" in m.get("package_id", "")):
        print(m["executable"])
'
)
if [ ${#bins[@]} -eq 0 ]; then
  echo "valgrind.sh: no test executable of abi-tests found" >&2
  exit 1
fi
# The FMI 3.0 exports must be among them (tests/abi/tests/fmi3.rs and fuzz3.rs).
for t in fmi3 fuzz3; do
  if ! printf '%s\n' "${bins[@]}" | grep -q "/$t-[0-9a-f]*\$"; then
    echo "valgrind.sh: the test executable of tests/abi/tests/$t.rs was not built" >&2
    exit 1
  fi
done

export FUZZ_SEQUENCES="${VALGRIND_FUZZ_SEQUENCES:-500}"
export FUZZ_CONTAINER_SEQUENCES="${VALGRIND_FUZZ_CONTAINER_SEQUENCES:-3}"
FUZZ3_DEFAULT=80
export FUZZ3_SEQUENCES="${VALGRIND_FUZZ3_SEQUENCES:-$FUZZ3_DEFAULT}"
# Under memcheck abi.rs runs on the three models (the container has container.rs and its
# fuzzer sequences here) and its damaged-state test widens its hang limit.
export ABI_UNDER_VALGRIND=1
start=$(date +%s)
status=0
for bin in "${bins[@]}"; do
  echo "== valgrind $(basename "$bin") (FUZZ_SEQUENCES=$FUZZ_SEQUENCES," \
    "FUZZ_CONTAINER_SEQUENCES=$FUZZ_CONTAINER_SEQUENCES, FUZZ3_SEQUENCES=$FUZZ3_SEQUENCES)" >&2
  t=$(date +%s)
  valgrind --tool=memcheck --error-exitcode=1 --leak-check=full --errors-for-leak-kinds=definite \
    --show-leak-kinds=definite --quiet \
    "$bin" --test-threads=1 "$@" || status=1
  echo "   $(basename "$bin"): $(($(date +%s) - t)) s" >&2
done
echo "valgrind.sh: $([ $status -eq 0 ] && echo clean || echo FAILED) in $(($(date +%s) - start)) s" >&2
exit $status
