"""The orchestrator's verdict on an FMU against fmpy's, on the same files.

The orchestrator refuses an FMU (an error) only where fmpy's `simulate_fmu` refuses it, or
where the run would be wrong; everything else that breaks FMI 2.0, and everything fmpy's
`validate_fmu` flags, is a warning, printed once with its line and rule
(docs/decisions.md, "Errors and warnings of the validation"). Checked here on:

* the broken descriptions of fmi2-model's validation tests (the `broken!` cases of
  fmi2-model/src/tests/validate.rs, read from that file: each is valid.xml with one rule
  broken), packed with tests/fixtures/store.c, a binary that accepts any GUID and value
  reference, so that only the description decides;
* the broken variants of the C test FMU's description (the `Broken` cases of
  orchestrator/tests/validation.rs, with their own binary, lag.c): the ones that test
  expects refused are exactly those fmpy refuses;
* descriptions in the styles of the exporters in use (Dymola, OpenModelica, Simulink, the
  Reference FMUs, fmpy's own writer), with the same binary;
* FMUs built at test time by a real third-party exporter, PythonFMU 0.7 (calculated
  outputs without <InitialUnknowns>, a binary that needs libpython in the process): each
  runs through `orchestrator simulate` and `orchestrator run` and matches fmpy to 1e-14.

Everything is built in a temporary folder at test time (cc and pythonfmu); nothing outside
the repository is read.
"""
import os
import re
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.model_description import _write_fmi2_model_description
from fmpy.validation import validate_fmu

from conftest import ROOT, sh
from xcheck import read_table

VALID_XML = (ROOT / "fmi2-model" / "src" / "tests" / "valid.xml").read_text()
CASES_RS = ROOT / "fmi2-model" / "src" / "tests" / "validate.rs"

# Where the orchestrator deliberately refuses what fmpy simulates, and why.
DELIBERATE = {
    "a_dependency_index_of_zero_breaks_model_structure_index":
        "fmpy reads dependency index 0 as the last variable (a negative Python index); it points "
        "nowhere, and the orchestrator builds its Gauss-Seidel order on the dependencies",
}
# Refused (by both) before the validation, with a message that says what the FMU is instead
# of a rule (not co-simulation; an FMI 2.0 body under fmiVersion="3.0"), and the phrase of it
# that tells the user so.
REFUSED_BEFORE_VALIDATION = {
    "a_description_without_co_simulation_or_model_exchange_is_a_missing_element":
        "FMI 2.0 co-simulation",
    "another_fmi_version_is_an_attribute_value_problem":
        "has FMI 2.0 <ScalarVariable> elements",
}
# Where the line fmpy names is not the line of the mistake, and why.
OTHER_LINE = {
    "a_moved_element_is_one_element_order_problem":
        "fmpy (the XSD) names the element after the moved one, the orchestrator the moved one",
    "a_unit_defined_twice_breaks_definition_name":
        "fmpy keeps the second definition, which lacks the display unit, and names the variable "
        "that uses it; the orchestrator names the second definition",
}


def broken_cases():
    """(name, rule, xml) of each `broken!` case: valid.xml with the case's edits."""
    src = CASES_RS.read_text()
    block = src[src.index("broken! {"):src.index("#[test]\nfn every_rule_has_a_broken_description")]
    string = r'(?:r#"(.*?)"#|"((?:[^"\\]|\\.)*)")'

    def text(m):
        return m.group(1) if m.group(1) is not None else m.group(2).encode().decode("unicode_escape")

    cases = []
    for m in re.finditer(r"(\w+): \"([\w-]+)\",\s*\[(.*?)\],\s*" + string + ";", block, re.S):
        edits = [text(s) for s in re.finditer(string, m.group(3))]
        xml = VALID_XML
        for old, new in zip(edits[0::2], edits[1::2]):
            assert xml.count(old) == 1, f"{m.group(1)}: {old!r} is not once in valid.xml"
            xml = xml.replace(old, new)
        cases.append((m.group(1), m.group(2), xml))
    return cases


BROKEN = broken_cases()


def test_every_broken_description_is_read():
    # the count of the cases in validate.rs: a case the regular expression missed shows here
    n = len(re.findall(r"^    \w+: \"[\w-]+\",", CASES_RS.read_text(), re.M))
    assert len(BROKEN) == n and n >= 56, (len(BROKEN), n)


@pytest.fixture(scope="session")
def store_so(tmp_path_factory):
    out = tmp_path_factory.mktemp("store") / "store.so"
    cc = os.environ.get("CC", "cc")
    sh([cc, "-shared", "-fPIC", "-O2", "-o", out, ROOT / "tests" / "fixtures" / "store.c"])
    return out


def pack(path, xml, so):
    """An FMU of `xml` whose binary is `so`, under the description's modelIdentifier."""
    ids = re.findall(r'<(?:CoSimulation|ModelExchange)[^>]*modelIdentifier="([^"]+)"', xml)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", xml)
        for i in dict.fromkeys(ids or ["m"]):
            z.write(so, f"binaries/linux64/{i}.so")
    return path


def fmpy_simulates(fmu):
    """None if fmpy's simulate_fmu runs the FMU (0.1 s), else why it refuses."""
    try:
        simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=0.1, output_interval=0.05)
        return None
    except Exception as e:  # fmpy raises ValidationError, KeyError, IndexError, …
        return f"{type(e).__name__}: {e}"


def ours(orchestrator, fmu, tmp_path, env=None):
    p = subprocess.run([str(orchestrator), "simulate", str(fmu), "--stop", "0.1", "--step", "0.05",
                        "--out", str(tmp_path / f"{fmu.stem}_out.csv")],
                       capture_output=True, text=True, timeout=120, env=env)
    return p.returncode, p.stderr


def fmpy_lines(problems):
    """The lines fmpy's messages name: "(line 23)", "(line 18, column 0)"."""
    return {int(n) for p in problems for n in re.findall(r"\(line (\d+)", p)}


@pytest.mark.parametrize("name,rule,xml", BROKEN, ids=[c[0] for c in BROKEN])
def test_broken_description_verdict_matches_fmpy(orchestrator, store_so, tmp_path, name, rule, xml):
    fmu = pack(tmp_path / f"{name}.fmu", xml, store_so)
    refused_by_fmpy = fmpy_simulates(fmu)
    flagged_by_fmpy = validate_fmu(str(fmu))
    code, err = ours(orchestrator, fmu, tmp_path)
    assert f"{fmu.name}" in err, err
    if name in REFUSED_BEFORE_VALIDATION:
        assert refused_by_fmpy and code == 2 and REFUSED_BEFORE_VALIDATION[name] in err, (refused_by_fmpy, err)
        return
    assert f"[{rule}]" in err, f"{name}: our message names the rule {rule}:\n{err}"
    if name in DELIBERATE:
        assert refused_by_fmpy is None and code == 2, (name, refused_by_fmpy, code, err)
        return
    if refused_by_fmpy is None:
        assert code == 0, f"{name}: fmpy simulates it, we refuse it:\n{err}"
        assert "warn" in err and err.count(f"[{rule}]") == 1, f"{name}: one warning:\n{err}"
    else:
        assert code == 2, f"{name}: fmpy refuses it ({refused_by_fmpy}), we run it:\n{err}"
        assert "does not follow FMI 2.0" in err, err
    # whatever validate_fmu flags we flag too, on a line fmpy names where it names one
    assert not flagged_by_fmpy or "line " in err, (flagged_by_fmpy, err)
    ours_lines = {int(n) for n in re.findall(r"line (\d+):", err)}
    if fmpy_lines(flagged_by_fmpy) and name not in OTHER_LINE:
        assert fmpy_lines(flagged_by_fmpy) & ours_lines, (flagged_by_fmpy, err)


def test_broken_descriptions_agree_with_fmpy_but_for_the_deliberate_difference(orchestrator, store_so, tmp_path):
    """The tally: the verdicts of all cases against fmpy's, in one table."""
    agree, differ = [], []
    for name, rule, xml in BROKEN:
        fmu = pack(tmp_path / f"{name}.fmu", xml, store_so)
        code, _ = ours(orchestrator, fmu, tmp_path)
        (agree if (fmpy_simulates(fmu) is None) == (code == 0) else differ).append(name)
    assert differ == list(DELIBERATE), differ
    assert len(agree) == len(BROKEN) - len(DELIBERATE)


def test_a_latin1_description_that_says_so_runs_with_a_warning_as_in_fmpy(orchestrator, store_so, tmp_path):
    """FMI 2.0 wants UTF-8; fmpy (lxml) reads the encoding the declaration names."""
    xml = VALID_XML.replace('encoding="UTF-8"', 'encoding="ISO-8859-1"').replace('modelName="M"', 'modelName="M°"')
    fmu = tmp_path / "latin1.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", xml.encode("latin-1"))
        z.write(store_so, "binaries/linux64/m.so")
    assert fmpy_simulates(fmu) is None and validate_fmu(str(fmu)) == []
    code, err = ours(orchestrator, fmu, tmp_path)
    assert code == 0 and "line 1:" in err and "[encoding]" in err, err
    p = subprocess.run([str(orchestrator), "info", str(fmu)], capture_output=True, text=True)
    assert "Model:          M°" in p.stdout, p.stdout


# --- the C test FMU's broken variants (orchestrator/tests/validation.rs) -------------------

LAG_DIR = ROOT / "orchestrator" / "tests" / "fixtures" / "c-fmu"


def lag_variants():
    """(name, refused, xml) of each `Broken` variant of the C test FMU's description."""
    src = (ROOT / "orchestrator" / "tests" / "validation.rs").read_text()
    xml0 = (LAG_DIR / "modelDescription.xml").read_text()
    string = r'(?:r#"(.*?)"#|"((?:[^"\\]|\\.)*)")'

    def text(m, i):
        return m.group(i) if m.group(i) is not None else m.group(i + 1).encode().decode("unicode_escape")

    out = []
    for m in re.finditer(r'name: "(\w+)",\s*from: ' + string + r",\s*to: " + string + r",.*?refused: (\w+)", src, re.S):
        old, new = text(m, 2), text(m, 4)
        assert xml0.count(old) == 1, m.group(1)
        out.append((m.group(1), m.group(6) == "true", xml0.replace(old, new)))
    return out


LAG_VARIANTS = lag_variants()


@pytest.fixture(scope="session")
def lag_so(tmp_path_factory):
    out = tmp_path_factory.mktemp("lag") / "lag.so"
    sh([os.environ.get("CC", "cc"), "-shared", "-fPIC", "-O2", "-o", out, LAG_DIR / "lag.c", "-lm"])
    return out


@pytest.mark.parametrize("name,refused,xml", LAG_VARIANTS, ids=[v[0] for v in LAG_VARIANTS])
def test_lag_variant_is_refused_exactly_where_fmpy_refuses_it(orchestrator, lag_so, tmp_path, name, refused, xml):
    """The variants orchestrator/tests/validation.rs expects refused are those fmpy refuses."""
    fmu = pack(tmp_path / f"{name}.fmu", xml, lag_so)
    assert (fmpy_simulates(fmu) is not None) == refused, (name, fmpy_simulates(fmu))
    code, err = ours(orchestrator, fmu, tmp_path)
    assert code == (2 if refused else 0), err


def test_every_lag_variant_is_read():
    assert len(LAG_VARIANTS) == 9


# --- exporter patterns: what the FMUs of the tools in use look like ---------------------

REFERENCE_FMU = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="BouncingBall" description="This model calculates the trajectory, over time, of a ball dropped from a height of 1 m." generationTool="Reference FMUs (v0.0.29)" guid="{1AE5E10D-9521-4DE3-80B9-D0EAAA7D5AF1}" numberOfEventIndicators="1">
  <CoSimulation modelIdentifier="BouncingBall" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Position"><Real quantity="Position" unit="m"/></SimpleType>
    <SimpleType name="Velocity"><Real quantity="Velocity" unit="m/s"/></SimpleType>
    <SimpleType name="Acceleration"><Real quantity="Acceleration" unit="m/s2"/></SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Log events"/>
    <Category name="logStatusError" description="Log error messages"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="3" stepSize="1e-2"/>
  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous" description="Simulation time"><Real/></ScalarVariable>
    <ScalarVariable name="h" valueReference="1" causality="output" variability="continuous" initial="exact" description="Position of the ball"><Real start="1" declaredType="Position"/></ScalarVariable>
    <ScalarVariable name="der(h)" valueReference="2" causality="local" variability="continuous" initial="calculated" description="Derivative of h"><Real derivative="2" declaredType="Velocity"/></ScalarVariable>
    <ScalarVariable name="v" valueReference="3" causality="output" variability="continuous" initial="exact" description="Velocity of the ball"><Real start="0" reinit="true" declaredType="Velocity"/></ScalarVariable>
    <ScalarVariable name="der(v)" valueReference="4" causality="local" variability="continuous" initial="calculated" description="Derivative of v"><Real derivative="4" declaredType="Acceleration"/></ScalarVariable>
    <ScalarVariable name="g" valueReference="5" causality="parameter" variability="fixed" initial="exact" description="Gravity acting on the ball"><Real start="-9.81" declaredType="Acceleration"/></ScalarVariable>
    <ScalarVariable name="e" valueReference="6" causality="parameter" variability="tunable" initial="exact" description="Coefficient of restitution"><Real start="0.7" min="0.5" max="1"/></ScalarVariable>
    <ScalarVariable name="v_min" valueReference="7" variability="constant" initial="exact" description="Velocity below which the ball stops bouncing"><Real start="0.1" declaredType="Velocity"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2"/>
      <Unknown index="4"/>
    </Outputs>
    <Derivatives>
      <Unknown index="3" dependencies="4"/>
      <Unknown index="5" dependencies="6"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="3" dependencies="4"/>
      <Unknown index="5" dependencies="6"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""

DYMOLA = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="Plant.Mass"
  guid="{d2c5b8f1-0e1a-4a53-9d0b-3c2f1e4d5a60}"
  description="A mass on a spring"
  generationTool="Dymola Version 2024x (64-bit), 2023-10-06"
  generationDateAndTime="2024-03-01T10:00:00Z"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <ModelExchange
    modelIdentifier="Plant_Mass"
    canGetAndSetFMUstate="true"
    providesDirectionalDerivative="true"/>
  <CoSimulation
    modelIdentifier="Plant_Mass"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="true"
    maxOutputDerivativeOrder="1"
    canGetAndSetFMUstate="true"
    providesDirectionalDerivative="true"/>
  <UnitDefinitions>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/><DisplayUnit name="mm" factor="1000"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Modelica.Units.SI.Force"><Real quantity="Force" unit="N"/></SimpleType>
    <SimpleType name="Modelica.Units.SI.Mass"><Real quantity="Mass" unit="kg" min="0.0"/></SimpleType>
    <SimpleType name="Modelica.Units.SI.Position"><Real quantity="Length" unit="m"/></SimpleType>
    <SimpleType name="Modelica.Units.SI.TranslationalSpringConstant"><Real quantity="TranslationalSpringConstant" unit="N/m"/></SimpleType>
    <SimpleType name="Modelica.Units.SI.Velocity"><Real quantity="Velocity" unit="m/s"/></SimpleType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0.0" stopTime="1.0" tolerance="0.0001"/>
  <VendorAnnotations><Tool name="Dymola"><Dymola><Settings translation="default"/></Dymola></Tool></VendorAnnotations>
  <ModelVariables>
    <!-- Index for next variable = 1 -->
    <ScalarVariable name="f" valueReference="352321536" description="Applied force" causality="input"><Real declaredType="Modelica.Units.SI.Force" start="0"/></ScalarVariable>
    <!-- Index for next variable = 2 -->
    <ScalarVariable name="m" valueReference="16777216" description="Mass" causality="parameter" variability="fixed"><Real declaredType="Modelica.Units.SI.Mass" start="1"/></ScalarVariable>
    <!-- Index for next variable = 3 -->
    <ScalarVariable name="c" valueReference="16777217" description="Spring constant" causality="parameter" variability="tunable"><Real declaredType="Modelica.Units.SI.TranslationalSpringConstant" start="10"/></ScalarVariable>
    <!-- Index for next variable = 4 -->
    <ScalarVariable name="body.s" valueReference="33554432" description="Position" causality="output" initial="exact"><Real declaredType="Modelica.Units.SI.Position" displayUnit="mm" start="0.1"/></ScalarVariable>
    <!-- Index for next variable = 5 -->
    <ScalarVariable name="der(body.s)" valueReference="587202560"><Real unit="m/s" derivative="4"/></ScalarVariable>
    <!-- Index for next variable = 6 -->
    <ScalarVariable name="body.v" valueReference="33554433" description="Velocity" initial="exact"><Real declaredType="Modelica.Units.SI.Velocity" start="0"/></ScalarVariable>
    <!-- Index for next variable = 7 -->
    <ScalarVariable name="der(body.v)" valueReference="587202561"><Real unit="m/s2" derivative="6"/></ScalarVariable>
    <!-- Index for next variable = 8 -->
    <ScalarVariable name="body.v_alias" valueReference="33554433" description="Velocity, alias"><Real declaredType="Modelica.Units.SI.Velocity"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="4" dependencies="" dependenciesKind=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="5" dependencies="6" dependenciesKind="fixed"/>
      <Unknown index="7" dependencies="1 2 3 4 6" dependenciesKind="dependent fixed fixed dependent dependent"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="5" dependencies="6" dependenciesKind="dependent"/>
      <Unknown index="7" dependencies="1 2 3 4 6" dependenciesKind="dependent dependent dependent dependent dependent"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""

OPENMODELICA = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="Lag"
  guid="{0c8d5a0e-5f0e-4a8c-b2b1-6a6f3f0c1e2d}"
  description=""
  generationTool="OpenModelica Compiler OMCompiler v1.22.1"
  generationDateAndTime="2024-02-20T09:00:00Z"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="Lag"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously = "false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="false"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"
    providesDirectionalDerivative="false">
    <SourceFiles>
      <File name="Lag.c" />
      <File name="Lag_functions.c" />
    </SourceFiles>
  </CoSimulation>
  <LogCategories>
    <Category name="logEvents" description="logEvents" />
    <Category name="logSingularLinearSystems" description="logSingularLinearSystems" />
    <Category name="logStatusWarning" description="logStatusWarning" />
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="1.0" tolerance="1e-06" stepSize="0.002"/>
  <ModelVariables>
  <!-- Index of variable = "1" -->
  <ScalarVariable
    name="x"
    valueReference="0"
    variability="continuous"
    causality="local"
    initial="exact">
    <Real start="1.0"/>
  </ScalarVariable>
  <!-- Index of variable = "2" -->
  <ScalarVariable
    name="der(x)"
    valueReference="1"
    variability="continuous"
    causality="local"
    initial="calculated">
    <Real derivative="1"/>
  </ScalarVariable>
  <!-- Index of variable = "3" -->
  <ScalarVariable
    name="k"
    valueReference="2"
    variability="fixed"
    causality="parameter"
    initial="exact">
    <Real start="2.0"/>
  </ScalarVariable>
  <!-- Index of variable = "4" -->
  <ScalarVariable
    name="u"
    valueReference="3"
    variability="continuous"
    causality="input">
    <Real start="0.0"/>
  </ScalarVariable>
  <!-- Index of variable = "5" -->
  <ScalarVariable
    name="y"
    valueReference="4"
    variability="continuous"
    causality="output"
    initial="calculated">
    <Real/>
  </ScalarVariable>
  <!-- Index of variable = "6" -->
  <ScalarVariable
    name="time"
    valueReference="5"
    description="the model's own clock, as a local"
    variability="continuous"
    causality="local"
    initial="calculated">
    <Real/>
  </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies="1" dependenciesKind="dependent" />
    </Outputs>
    <Derivatives>
      <Unknown index="2" dependencies="1 3 4" dependenciesKind="dependent dependent dependent" />
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="2" dependencies="1 3 4" dependenciesKind="dependent dependent dependent" />
      <Unknown index="5" dependencies="1" dependenciesKind="dependent" />
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""

SIMULINK = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="controller" guid="{5e9f0a8b-7c6d-4e3f-a2b1-0c9d8e7f6a5b}" description="Simulink model controller" author="" version="1.12" generationTool="Simulink (R2023b)" generationDateAndTime="2024-01-15T08:30:00Z" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="controller" canHandleVariableCommunicationStepSize="false" canBeInstantiatedOnlyOncePerProcess="true" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.01"/>
  <VendorAnnotations>
    <Tool name="Simulink"><Simulink><ImportCompatibility requireRelease="all" requireMATLABOnPath="no"/><SimulinkModelInterface><Inport blockPath="controller/ref" dataType="double" portName="ref" portNumber="1" sampleTime="[0.01 0]" unit="" dimension="[1]"/></SimulinkModelInterface></Simulink></Tool>
  </VendorAnnotations>
  <ModelVariables>
    <ScalarVariable name="ref" valueReference="0" description="ref" causality="input" variability="discrete"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="meas" valueReference="1" description="meas" causality="input" variability="discrete"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="cmd" valueReference="2" description="cmd" causality="output" variability="discrete" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="Parameters.Kp" valueReference="3" description="Kp" causality="parameter" variability="tunable"><Real start="1.5"/></ScalarVariable>
    <ScalarVariable name="Parameters.Ki" valueReference="4" description="Ki" causality="parameter" variability="tunable"><Real start="0.2"/></ScalarVariable>
    <ScalarVariable name="Parameters.sat.UpperLimit" valueReference="5" description="sat.UpperLimit" causality="parameter" variability="tunable"><Real start="10"/></ScalarVariable>
    <ScalarVariable name="integrator.state" valueReference="6" description="discrete state" causality="local" variability="discrete" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="0" description="mode" causality="parameter" variability="tunable"><Integer start="1"/></ScalarVariable>
    <ScalarVariable name="enable" valueReference="0" description="enable" causality="parameter" variability="tunable"><Boolean start="true"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies="1 2 4 5 6" dependenciesKind="dependent dependent dependent dependent dependent"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3" dependencies="1 2 4 5 6" dependenciesKind="dependent dependent dependent dependent dependent"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""

EXPORTERS = {"reference_fmu": REFERENCE_FMU, "dymola": DYMOLA, "openmodelica": OPENMODELICA, "simulink": SIMULINK}


def fmpy_written(tmp_path):
    """The Reference-FMU description as fmpy's own writer writes it (fmpy-generated)."""
    src = tmp_path / "reference_src"
    src.mkdir()
    (src / "modelDescription.xml").write_text(REFERENCE_FMU)
    md = read_model_description(str(src), validate=False)
    md.generationTool = "FMPy"
    out = tmp_path / "fmpy_written.xml"
    _write_fmi2_model_description(md, out)
    return out.read_text()


def exporter_fmu(style, tmp_path, so):
    xml = fmpy_written(tmp_path) if style == "fmpy" else EXPORTERS[style]
    return pack(tmp_path / f"{style}.fmu", xml, so)


@pytest.mark.parametrize("style", [*EXPORTERS, "fmpy"])
def test_exporter_style_runs_as_in_fmpy(orchestrator, store_so, tmp_path, style):
    fmu = exporter_fmu(style, tmp_path, store_so)
    assert fmpy_simulates(fmu) is None, "fmpy simulates every exporter style"
    flagged_by_fmpy = validate_fmu(str(fmu))
    code, err = ours(orchestrator, fmu, tmp_path)
    assert code == 0, f"{style}: fmpy simulates it, we refuse it:\n{err}"
    # where validate_fmu flags something, we warn; what we warn about has its line and rule
    assert not flagged_by_fmpy or re.search(r"line \d+: .* \[[\w-]+\]", err), (flagged_by_fmpy, err)
    for line in err.splitlines():
        if line.startswith("  line "):
            assert re.search(r"\[[\w-]+\]$", line), line


def test_parameters_in_dependency_lists_are_a_warning_not_an_error(orchestrator, store_so, tmp_path):
    """The Reference FMUs' BouncingBall: der(v) depends on the parameter g."""
    fmu = exporter_fmu("reference_fmu", tmp_path, store_so)
    code, err = ours(orchestrator, fmu, tmp_path)
    assert code == 0 and "[dependencies]" in err and "warn" in err, err
    p = subprocess.run([str(orchestrator), "info", str(fmu)], capture_output=True, text=True)
    assert p.returncode == 0 and "Warnings (the FMU runs" in p.stdout and "0 errors" in p.stdout, p.stdout


# --- PythonFMU ---------------------------------------------------------------------------

PYTHONFMU_LAG = '''
import math
from pythonfmu import Fmi2Causality, Fmi2Variability, Fmi2Slave, Real, Integer, Boolean


class Lag(Fmi2Slave):
    author = "the orchestrator's tests"
    description = "first-order lag, x' = -k x + u, integrated exactly over each step"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.k = 2.0
        self.u = 1.0
        self.x = 0.5
        self.y = 0.5
        self.steps = 0
        self.positive = True
        self.register_variable(Real("k", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output))
        # PythonFMU's default variability is continuous, which only a Real may have (fmpy
        # refuses that too): an Integer or Boolean output needs discrete
        self.register_variable(Integer("steps", causality=Fmi2Causality.output, variability=Fmi2Variability.discrete))
        self.register_variable(Boolean("positive", causality=Fmi2Causality.output, variability=Fmi2Variability.discrete))

    def do_step(self, current_time, step_size):
        e = math.exp(-self.k * step_size)
        self.x = self.x * e + self.u * (1 - e) / self.k
        self.y = self.x + 0.1 * math.sin(current_time)
        self.steps += 1
        self.positive = self.y > 0
        return True
'''

PYTHONFMU_GAIN = '''
from pythonfmu import Fmi2Causality, Fmi2Variability, Fmi2Slave, Real


class Gain(Fmi2Slave):
    description = "y = g * u, direct feedthrough"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.g = 3.0
        self.u = 0.0
        self.y = 0.0
        self.register_variable(Real("g", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self.y = self.g * self.u
        return True
'''

H = 2.0 ** -7  # dyadic: fmpy's t_k + h and the orchestrator's t_k are the same numbers
STOP = 1.0


def libpython():
    """The libpython of this interpreter, which a PythonFMU binary needs in the process."""
    lib = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME")
    assert lib.is_file(), f"{lib}: this Python has no shared libpython, which PythonFMU FMUs need"
    return lib


@pytest.fixture(scope="session")
def pythonfmus(tmp_path_factory):
    d = tmp_path_factory.mktemp("pythonfmu")
    fmus = {}
    for name, source in {"Lag": PYTHONFMU_LAG, "Gain": PYTHONFMU_GAIN}.items():
        script = d / f"{name}.py"
        script.write_text(source)
        sh(["pythonfmu", "build", "-f", script, "-d", d], cwd=d,
           env={**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"})
        fmus[name] = d / f"{name}.fmu"
        assert fmus[name].is_file()
    return fmus


def with_libpython():
    return {**os.environ, "LD_PRELOAD": str(libpython())}


def test_pythonfmu_fmus_are_what_the_issue_describes(pythonfmus):
    """Calculated outputs in <Outputs>, no <InitialUnknowns>: validate_fmu flags it, and
    simulate_fmu runs it."""
    for fmu in pythonfmus.values():
        md = zipfile.ZipFile(fmu).read("modelDescription.xml").decode()
        assert 'generationTool="PythonFMU 0.7' in md and "<InitialUnknowns" not in md
        assert 'needsExecutionTool="true"' in md
        assert any("InitialUnknowns" in p for p in validate_fmu(str(fmu)))
        assert fmpy_simulates(fmu) is None


def test_pythonfmu_without_libpython_says_what_it_needs_and_how_to_provide_it(orchestrator, pythonfmus, tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "LD_PRELOAD"}
    code, err = ours(orchestrator, pythonfmus["Lag"], tmp_path, env=env)
    assert code == 2, err
    for needle in ["Lag.fmu", "needs a Python interpreter in the process", "libpython", "PythonFMU 0.7.0",
                   'needsExecutionTool="true"', "LD_PRELOAD"]:
        assert needle in err, f"{needle!r} missing:\n{err}"
    assert "check with `ldd`" not in err


@pytest.mark.parametrize("name", ["Lag", "Gain"])
def test_pythonfmu_simulate_matches_fmpy(orchestrator, pythonfmus, tmp_path, name):
    fmu = pythonfmus[name]
    sv = {"k": 3.0} if name == "Lag" else {"g": -1.5}
    r = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=STOP, output_interval=H, start_values=sv)
    p = subprocess.run([str(orchestrator), "simulate", str(fmu), "--stop", repr(STOP), "--step", repr(H),
                        "--out", str(tmp_path / "ours.csv"), "--start-values", *[f"{k}={v}" for k, v in sv.items()]],
                       capture_output=True, text=True, env=with_libpython(), timeout=300)
    assert p.returncode == 0, p.stderr
    assert p.stderr.count("modelDescription.xml breaks FMI 2.0") == 1, "the warning, once:\n" + p.stderr
    assert "[initial-unknowns]" in p.stderr, p.stderr
    assert_matches(read_table(tmp_path / "ours.csv"), r, "")


def assert_matches(table, r, prefix):
    """Every output of fmpy's result `r` is column `prefix + name` of `table`, to 1e-14
    (Booleans as 0 and 1), at the same times."""
    assert np.array_equal(table.time, r["time"])
    for out in r.dtype.names[1:]:
        np.testing.assert_allclose(table.column(prefix + out), r[out].astype(np.float64), rtol=1e-14, atol=0,
                                   err_msg=prefix + out)


def test_pythonfmu_run_matches_fmpy(orchestrator, pythonfmus, tmp_path):
    """Three PythonFMU instances of two FMUs in one run: lag_a with the defaults, lag_b with
    start values, and the gain fed by lag_a. Each lag matches fmpy's simulate_fmu with the
    same start values; the gain's step from t_k gets lag_a's output at t_k, and PythonFMU's
    gain computes y in do_step, so gain.y(t_k+1) = g lag_a.y(t_k) and gain.y(0) = 0.

    Two different PythonFMU FMUs in one process also prove that each file's library stays
    loaded as long as the file: the copy of PythonFMU's binary that started the interpreter
    finalizes it when it is unloaded, and the other copy's fmi2FreeInstance would then
    crash (it did, with SIGSEGV, when the instances' bindings were the only ones)."""
    lag, gain = pythonfmus["Lag"], pythonfmus["Gain"]
    sv = {"k": 3.0, "u": -0.5}
    (tmp_path / "s.toml").write_text(
        'connections = ["lag_a.y -> gain.u"]\n'
        f"[experiment]\nstart = 0.0\nstop = {STOP!r}\nstep = {H!r}\n"
        f'[fmus]\nlag = "{lag}"\ngain = "{gain}"\n'
        '[[instances]]\nname = "lag_a"\nfmu = "lag"\n'
        '[[instances]]\nname = "lag_b"\nfmu = "lag"\nstart = { k = 3.0, u = -0.5 }\n'
        '[[instances]]\nname = "gain"\nfmu = "gain"\n')
    p = subprocess.run([str(orchestrator), "run", str(tmp_path / "s.toml"), "--out", str(tmp_path / "run"),
                        "--no-plots"], capture_output=True, text=True, env=with_libpython(), timeout=300)
    assert p.returncode == 0, p.stderr
    for f in ("Lag.fmu", "Gain.fmu"):
        assert p.stderr.count(f"{f}: modelDescription.xml breaks FMI 2.0") == 1, "each file's warning once:\n" + p.stderr
    run = read_table(tmp_path / "run" / "results.csv")
    a = simulate_fmu(str(lag), fmi_type="CoSimulation", stop_time=STOP, output_interval=H)
    assert_matches(run, a, "lag_a.")
    b = simulate_fmu(str(lag), fmi_type="CoSimulation", stop_time=STOP, output_interval=H, start_values=sv)
    assert_matches(run, b, "lag_b.")
    y = run.column("gain.y")
    assert y[0] == 0.0
    np.testing.assert_array_equal(y[1:], 3.0 * a["y"][:-1])
