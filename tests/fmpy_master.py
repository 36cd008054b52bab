"""A co-simulation master on fmpy's FMU2Slave and FMU3Slave, written to be read.

It runs a scenario file of the orchestrator (the same TOML, parsed with tomllib) with the
same two master algorithms, and writes a results CSV with the same header, so that the two
can be compared value by value:

    python tests/fmpy_master.py scenarios/paper.toml --fmus out/fmus --out py.csv [--algorithm jacobi]

`--fmus DIR` says where `builtin:<name>` FMUs are (`orchestrator pack --out DIR` writes them;
for a scenario with a [network] table, `orchestrator pack --scenario FILE --out DIR`; with
`--fmi-version 3` it writes the FMI 3.0 ones). Each FMU is driven through the interface its
modelDescription.xml declares (`fmiVersion`): FMI 2.0 through FMU2Slave (setupExperiment,
enterInitializationMode, getReal/setReal, doStep); FMI 3.0 through FMU3Slave
(enterInitializationMode(startTime=, stopTime=), getFloat64/setFloat64, doStep, whose
terminateSimulation and earlyReturn must stay false: these FMUs never end a step early). The
algorithm, the order of calls and the values passed are the same for both.

The algorithms, with t_k = start + k*step:
* gauss-seidel: at t_k, for each instance in the order (feedthrough instances first, then
  the others, each group in scenario order; or [experiment] order): set its inputs from the
  current connection values and, if it has direct feedthrough, read its outputs at once and
  publish them. Record the row of t_k. Then step each instance in the order: set its inputs,
  doStep(t_k, h), and an instance without feedthrough publishes its outputs after its step.
* jacobi: at t_k, every instance sets its inputs from the values of t_k; record; every
  instance steps; then every instance publishes its outputs.
After initialization every instance publishes its outputs (scenario order), then the
feedthrough instances are fed and publish again (initial exchange), so that both algorithms
start from consistent values. A row holds the values on the wire as the algorithm used them
at t_k (for jacobi, the outputs read after the previous step).
"""
import argparse
import shutil
import tomllib
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave


class Slave:
    """One instance, whatever its FMI version: initialize, get_real, set_real, step."""

    def __init__(self, md, unzipdir, name):
        self.fmi3 = md.fmiVersion.startswith("3.")
        cls = FMU3Slave if self.fmi3 else FMU2Slave
        self.s = cls(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                     instanceName=name)
        self.s.instantiate()
        s = self.s
        if self.fmi3:
            self.get_real, self.set_real = s.getFloat64, s.setFloat64
            self.setters = {"Float64": s.setFloat64, "Int32": s.setInt32, "Boolean": s.setBoolean,
                            "String": s.setString}
        else:
            self.get_real, self.set_real = s.getReal, s.setReal
            self.setters = {"Real": s.setReal, "Integer": s.setInteger, "Boolean": s.setBoolean,
                            "String": s.setString}

    def enter_initialization(self, t0, stop):
        if self.fmi3:
            self.s.enterInitializationMode(startTime=t0, stopTime=stop)
        else:
            self.s.setupExperiment(startTime=t0, stopTime=stop)
            self.s.enterInitializationMode()

    def step(self, t, h):
        if self.fmi3:
            _, terminate, early_return, _ = self.s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            if terminate or early_return:
                raise RuntimeError(f"{self.s.instanceName}: doStep({t}, {h}) returned terminateSimulation = "
                                   f"{terminate}, earlyReturn = {early_return}")
        else:
            self.s.doStep(currentCommunicationPoint=t, communicationStepSize=h)


def run(scenario_path, fmu_dir, out_csv, algorithm=None):
    sc = tomllib.loads(Path(scenario_path).read_text())
    exp, rec_cfg = sc["experiment"], sc.get("record", {})
    t0, stop, h = exp["start"], exp["stop"], exp["step"]
    algorithm = algorithm or exp.get("algorithm", "gauss-seidel")
    n_steps = round((stop - t0) / h)
    every = round(rec_cfg.get("interval", h) / h)

    fmus = {}  # scenario FMU name -> (model description, unzipped folder)
    for key, src in sc["fmus"].items():
        builtin = src.startswith("builtin:")
        path = Path(fmu_dir) / f"{src.split(':', 1)[1]}.fmu" if builtin else Path(scenario_path).parent / src
        fmus[key] = (read_model_description(str(path)), extract(str(path)))

    inst, vrs, outputs, feedthrough = {}, {}, {}, set()
    for spec in sc["instances"]:
        md, unzipdir = fmus[spec["fmu"]]
        name = spec["name"]
        s = Slave(md, unzipdir, name)
        s.enter_initialization(t0, stop)
        byname = {v.name: v for v in md.modelVariables}
        for var, value in spec.get("start", {}).items():
            v = byname[var]
            s.setters[v.type]([v.valueReference], [value])
        s.s.exitInitializationMode()
        inst[name] = s
        vrs[name] = {v.name: v.valueReference for v in md.modelVariables}
        outputs[name] = [v.name for v in md.modelVariables if v.causality == "output"]
        if any(o.dependencies is None or o.dependencies for o in md.outputs):
            feedthrough.add(name)
    names = [s["name"] for s in sc["instances"]]
    order = exp.get("order") or [n for n in names if n in feedthrough] + [n for n in names if n not in feedthrough]

    # Connections "a.x -> b.y", per instance: the value references it publishes and the
    # (input vr, source) pairs it is fed with, in the order of the scenario's list.
    pub = {n: [] for n in names}
    sub = {n: [] for n in names}
    for c in sc.get("connections", []):
        (si, sv), (di, dv) = (x.strip().split(".", 1) for x in c.split("->"))
        if vrs[si][sv] not in pub[si]:
            pub[si].append(vrs[si][sv])
        sub[di].append((vrs[di][dv], (si, vrs[si][sv])))
    value = {}  # (instance, vr) -> current value on the wire

    def publish(n):
        if pub[n]:
            value.update(zip(((n, vr) for vr in pub[n]), inst[n].get_real(pub[n])))

    def feed(n):
        if sub[n]:
            inst[n].set_real([vr for vr, _ in sub[n]], [value[src] for _, src in sub[n]])

    # A row holds the values on the wire, so every recorded variable is published too.
    columns = rec_cfg.get("variables") or [f"{n}.{v}" for n in names for v in outputs[n]]
    rec = [(i, vrs[i][v]) for i, v in (c.split(".", 1) for c in columns)]
    for i, vr in rec:
        if vr not in pub[i]:
            pub[i].append(vr)

    with open(out_csv, "w") as f:
        f.write(",".join(["time"] + columns) + "\n")

        def record(t):
            f.write(",".join(repr(float(x)) for x in [t] + [value[c] for c in rec]) + "\n")

        # Initial exchange: feedthrough instances see the others' initial outputs.
        for n in names:
            publish(n)
        for n in order:
            if n in feedthrough:
                feed(n)
                publish(n)
        for k in range(n_steps + 1):
            t = t0 + k * h
            for n in order:
                feed(n)
                if algorithm == "gauss-seidel" and n in feedthrough:
                    publish(n)
            if k % every == 0 or k == n_steps:
                record(t)
            if k == n_steps:
                break
            for n in order:
                if algorithm == "gauss-seidel":
                    feed(n)
                inst[n].step(t, h)
                if algorithm == "gauss-seidel" and n not in feedthrough:
                    publish(n)
            if algorithm == "jacobi":
                for n in order:
                    publish(n)
    for s in inst.values():
        s.s.terminate()
        s.s.freeInstance()
    for _, unzipdir in fmus.values():
        shutil.rmtree(unzipdir, ignore_errors=True)


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scenario")
    p.add_argument("--fmus", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--algorithm", choices=["gauss-seidel", "jacobi"])
    a = p.parse_args()
    run(a.scenario, a.fmus, a.out, a.algorithm)
