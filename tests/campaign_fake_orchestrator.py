#!/usr/bin/env python3
"""A stand-in for `orchestrator campaign` that honours the campaign CLI contract
(`--list --json`, `--serve`, `--collect`) with trivial cases, for what the real binary
cannot be made to do on purpose: a serve process that dies on a given case, and campaigns
of 10 000 cases whose cases cost nothing (the client's memory benchmark).

    campaign_fake_orchestrator.py campaign FILE --list --json
    campaign_fake_orchestrator.py campaign FILE --out DIR --serve
    campaign_fake_orchestrator.py campaign FILE --out DIR --collect

FILE is a tiny TOML file: `cases = N` (required), `seconds = S` (each case's duration),
`die_on = "ID"` (the serve process exits with 101 the first time it gets that case; a
marker file in DIR remembers that it did), `die_always = "ID"` (every serve process
that gets that case exits with 101), `real = "PATH"` (forward --list and --collect to
that orchestrator, with the campaign file `real_campaign`, instead; the serve process
then answers `done` at once for any id and writes nothing: the client's memory benchmark
on a real listing, python -m formation_campaign.bench client-memory).
"""
import json
import os
import sys
import time
import tomllib
from pathlib import Path


def fail(message, code=2):
    print(message, file=sys.stderr)
    sys.exit(code)


def load(path):
    try:
        with open(path, "rb") as f:
            spec = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as e:
        fail(f"{path}: {e}")
    if not isinstance(spec.get("cases"), int) or spec["cases"] < 1:
        fail(f"{path}: field `cases`: expected a positive integer; fix: cases = 12")
    return spec


def case_id(i):
    return f"c{i:05d}"


def write_row(out, cid, index):
    folder = out / "cases" / cid
    folder.mkdir(parents=True, exist_ok=True)
    tmp = folder / f".row.json.{os.getpid()}"
    tmp.write_text(json.dumps({"id": cid, "index": index, "complete": True, "value": index * index}) + "\n")
    os.replace(tmp, folder / "row.json")


def main(argv):
    argv = [a for a in argv if a not in ("-q", "--quiet")]
    if len(argv) < 2 or argv[0] != "campaign":
        fail("usage: campaign FILE (--list --json | --out DIR --serve | --out DIR --collect)")
    path, flags = argv[1], argv[2:]
    spec = load(path)
    out = Path(flags[flags.index("--out") + 1]) if "--out" in flags else Path("out") / f"campaign-{Path(path).stem}"
    real = spec.get("real")
    if real and ("--list" in flags or "--collect" in flags):
        os.execv(real, [real, "campaign", spec["real_campaign"]] + flags)
    n = spec["cases"]
    if "--list" in flags:
        for i in range(n):
            print(json.dumps({"index": i, "id": case_id(i), "factors": {"i": i}, "rerun": f"fake {i}"}))
    elif "--serve" in flags and real:
        for line in sys.stdin:
            print(f"done {line.strip()}", flush=True)
    elif "--serve" in flags:
        index = {case_id(i): i for i in range(n)}
        for line in sys.stdin:
            cid = line.strip()
            if cid == spec.get("die_always"):
                print(f"fake serve: dying on {cid}, as always", file=sys.stderr, flush=True)
                os._exit(101)
            if cid == spec.get("die_on"):
                marker = out / f"died-{cid}"
                if not marker.exists():
                    marker.parent.mkdir(parents=True, exist_ok=True)
                    marker.write_text("")
                    print(f"fake serve: dying on {cid} as told", file=sys.stderr, flush=True)
                    os._exit(101)
            if cid not in index:
                print(f"error {cid} no such case", flush=True)
                continue
            time.sleep(spec.get("seconds", 0.0))
            write_row(out, cid, index[cid])
            print(f"done {cid}", flush=True)
    elif "--collect" in flags:
        rows, missing = [], 0
        for i in range(n):
            row = out / "cases" / case_id(i) / "row.json"
            if row.is_file():
                rows.append(row.read_text())
            else:
                missing += 1
        (out / "campaign.csv").write_text("".join(rows))
        (out / "summary.md").write_text(f"{len(rows)} rows\n")
        print(f"{missing} cases have no row yet")
    else:
        fail("expected --list, --serve or --collect")


if __name__ == "__main__":
    main(sys.argv[1:])
