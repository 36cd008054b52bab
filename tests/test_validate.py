"""fmpy's validate_fmu finds no problem in the packed FMUs (paper graph and second graph)."""
import subprocess
import sys
import tomllib
import zipfile

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from conftest import ROOT


@pytest.mark.parametrize("model", ["uav", "ugv", "network"])
def test_validate_fmu(fmus, model):
    assert validate_fmu(str(fmus[model])) == []


def test_validate_network_packed_for_second_scenario(second_fmus):
    path = second_fmus["network"]
    assert validate_fmu(str(path)) == []
    # ... and it really is the second graph: agents 1..6, its edges and pins, seed 7
    names = {v.name for v in read_model_description(str(path)).modelVariables}
    assert {"a6_xi_p_x", "a3_xi_p_z", "w_1_3", "w_2_3", "w_5_6", "b_1", "b_5"} <= names
    assert not {"a7_xi_p_x", "a4_xi_p_z", "w_3_4", "w_5_9", "w_6_7", "b_2"} & names
    with zipfile.ZipFile(path) as z:
        net = tomllib.loads(z.read("resources/network.toml").decode())
    assert net["seed"] == 7 and len(net["agents"]) == 6 and len(net["faults"]) == 3


def test_second_scenario_is_generated():
    """scenarios/second.toml is what tests/make_second_scenario.py writes."""
    r = subprocess.run([sys.executable, ROOT / "tests" / "make_second_scenario.py", "--check"])
    assert r.returncode == 0, "scenarios/second.toml is stale: run python tests/make_second_scenario.py"
