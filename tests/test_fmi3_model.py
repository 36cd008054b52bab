"""fmpy's schema check and its model-description rules find no problem in what fmi3-model writes.

The FMI 3.0 descriptions come from the crate's example `write_sample` (fmi3-model/examples):
the network-like model it builds in code (arrays sized by a structural parameter, every base
type but Clock) and the crate's two samples read and written again. The other way round,
each mistake fmpy finds in a broken copy of the BouncingBall sample, fmi3-model's rules find
too (write_sample exits with 1 and prints the problems).
"""
import subprocess

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_model_description

from conftest import ROOT

DATA = ROOT / "fmi3-model" / "tests" / "data"


def write_sample(out, source=None):
    args = ["cargo", "run", "--release", "-q", "-p", "fmi3-model", "--example", "write_sample", "--", str(out)]
    if source is not None:
        args.append(str(source))
    p = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, f"write_sample exited with {p.returncode}\n{p.stderr[-3000:]}"
    return out


def fmpy_problems(path):
    """The schema check (read_model_description raises on a schema violation) and the rules."""
    md = read_model_description(str(path), validate=True)
    return md, validate_model_description(md, validate_variable_names=True, validate_model_structure=True)


@pytest.mark.parametrize("source", [None, "BouncingBall.xml", "Arrays.xml"])
def test_fmpy_finds_no_problem_in_what_fmi3_model_writes(tmp_path, source):
    out = write_sample(tmp_path / "modelDescription.xml", DATA / source if source else None)
    md, problems = fmpy_problems(out)
    assert problems == []
    assert md.fmiVersion == "3.0"


def test_fmpy_reads_the_arrays_and_types_as_written(tmp_path):
    md, _ = fmpy_problems(write_sample(tmp_path / "modelDescription.xml"))
    by_name = {v.name: v for v in md.modelVariables}
    assert by_name["n"].type == "UInt64" and by_name["n"].causality == "structuralParameter"
    assert [d.variable.name for d in by_name["w"].dimensions] == ["n", "n"]
    assert [d.variable.name for d in by_name["zeta_p"].dimensions] == ["n"]
    assert {v.type for v in md.modelVariables} == {
        "Float64", "UInt64", "Boolean", "UInt32", "Float32", "Int8", "Int64", "String", "Binary", "Enumeration",
        "UInt16"}
    assert [o.variable.name for o in md.outputs] == ["zeta_p", "links"]
    assert md.coSimulation.modelIdentifier == "network"


def test_the_check_fails_on_a_broken_file(tmp_path):
    """The control: the same check refuses a file with a schema violation, so a pass above means something."""
    out = write_sample(tmp_path / "modelDescription.xml")
    broken = tmp_path / "broken.xml"
    broken.write_text(out.read_text().replace('causality="input"', 'causality="inputs"', 1))
    with pytest.raises(Exception, match="inputs"):
        fmpy_problems(broken)


BROKEN = {
    # what fmpy's validation reports, fmi3-model's rules report too
    "a parameter without start": ('name="g" valueReference="5" causality="parameter" variability="fixed" '
                                  'initial="exact" declaredType="Acceleration" start="-9.81"',
                                  'name="g" valueReference="5" causality="parameter" variability="fixed" '
                                  'initial="exact" declaredType="Acceleration"'),
    "a continuous parameter": ('causality="parameter" variability="fixed"', 'causality="parameter" variability="continuous"'),
    "an undefined unit": ('unit="m/s2"', 'unit="m/s^2"'),
    "an undefined display unit": ('displayUnit="cm"', 'displayUnit="mm"'),
    "a name twice": ('name="v_min"', 'name="e"'),
    "a value reference twice": ('name="v_min" valueReference="7"', 'name="v_min" valueReference="6"'),
    "no independent variable": ('causality="independent" variability="continuous"', 'causality="local" variability="continuous"'),
    "an output not in ModelStructure": ('<Output valueReference="3"/>', ''),
    "an initial unknown missing": ('<InitialUnknown valueReference="4"/>', ''),
    "a calculated start": ('causality="output" variability="continuous" initial="exact"',
                           'causality="output" variability="continuous" initial="calculated"'),
}


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_what_fmpy_finds_fmi3_model_finds(tmp_path, case):
    old, new = BROKEN[case]
    text = (DATA / "BouncingBall.xml").read_text()
    assert old in text
    broken = tmp_path / "broken.xml"
    broken.write_text(text.replace(old, new, 1))
    try:
        _, problems = fmpy_problems(broken)
    except Exception as e:  # the schema check
        problems = [str(e)]
    assert problems, "fmpy finds the mistake"
    args = ["cargo", "run", "--release", "-q", "-p", "fmi3-model", "--example", "write_sample", "--",
            str(tmp_path / "out.xml"), str(broken)]
    p = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert p.returncode == 1 and p.stderr.strip(), f"fmi3-model finds no problem where fmpy finds {problems}"
