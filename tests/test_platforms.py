"""FMUs with a second platform merged in by `orchestrator pack --add-binaries`: fmpy
validates them with no problem, lists the added platform, and simulates them (on this
machine's linux64 / x86_64-linux binary). The second platform is a real cross build of the
C test FMUs (lag.c for FMI 2.0 linux32 by i686-linux-gnu-gcc, gain3.c with every other
FMI 3.0 function for aarch64-linux by aarch64-linux-gnu-gcc; scripts/ensure-deps.sh
installs both), as in orchestrator/tests/pack_platforms.rs."""
import re
import shutil
import subprocess
import zipfile

import pytest
from fmpy import simulate_fmu, supported_platforms
from fmpy.validation import validate_fmu

from conftest import ROOT, sh

MODELS = ("uav", "ugv", "network")
LAG_C = ROOT / "orchestrator" / "tests" / "fixtures" / "c-fmu" / "lag.c"
GAIN3_C = ROOT / "orchestrator" / "tests" / "fixtures" / "fmi3-c" / "gain3.c"


def cross_compile(cc, package, sources, out):
    if shutil.which(cc) is None:
        pytest.fail(f"{cc} is missing: install it with scripts/ensure-deps.sh (Debian package {package})")
    subprocess.run([cc, "-shared", "-fPIC", "-O2", "-o", str(out), *map(str, sources), "-lm"], check=True)


def fmi3_functions():
    # the one list, fmi3_slave::package3::FMI3_FUNCTIONS, that the pack's check uses
    text = (ROOT / "fmi3-slave" / "src" / "package3.rs").read_text()
    block = text[text.index("pub const FMI3_FUNCTIONS"):]
    names = re.findall(r'"(fmi3\w+)"', block[: block.index("];")])
    assert len(names) == 75
    return names


@pytest.fixture(scope="module")
def merged(orchestrator, tmp_path_factory):
    d = tmp_path_factory.mktemp("platforms")
    (d / "l32").mkdir()
    (d / "a64").mkdir()
    cross_compile("i686-linux-gnu-gcc", "gcc-i686-linux-gnu", [LAG_C], d / "l32" / "libuav.so")
    rest = d / "fmi3_rest.c"
    rest.write_text("".join(
        f'__attribute__((visibility("default"), weak)) int {f}(void) {{ return 3; }}\n' for f in fmi3_functions()))
    cross_compile("aarch64-linux-gnu-gcc", "gcc-aarch64-linux-gnu", [GAIN3_C, rest], d / "a64" / "libuav_fmi3.so")
    for m in ("ugv", "network"):
        shutil.copy(d / "l32" / "libuav.so", d / "l32" / f"lib{m}.so")
        shutil.copy(d / "a64" / "libuav_fmi3.so", d / "a64" / f"lib{m}_fmi3.so")
    sh([orchestrator, "pack", "--out", d / "v2", "--add-binaries", f"linux32={d / 'l32'}"])
    sh([orchestrator, "pack", "--fmi-version", "3", "--out", d / "v3", "--add-binaries", f"aarch64-linux={d / 'a64'}"])
    return {("2", m): d / "v2" / f"{m}.fmu" for m in MODELS} | {("3", m): d / "v3" / f"{m}.fmu" for m in MODELS}


# fmpy's names of the platforms: it reads binaries/linux32 as linux32 and knows no
# aarch64-linux (fmpy 0.3.32's supported_platforms), so FMI 3.0 shows only the native one there
@pytest.mark.parametrize("version,native,added,fmpy_names", [
    ("2", "linux64", "linux32", {"linux64", "linux32"}),
    ("3", "x86_64-linux", "aarch64-linux", {"linux64"}),
])
@pytest.mark.parametrize("model", MODELS)
def test_fmpy_validates_the_merged_fmu_and_lists_its_platforms(merged, version, native, added, fmpy_names, model):
    path = merged[(version, model)]
    assert validate_fmu(str(path)) == []
    assert set(supported_platforms(str(path))) == fmpy_names
    with zipfile.ZipFile(path) as z:
        binaries = sorted(n for n in z.namelist() if n.startswith("binaries/"))
    assert binaries == sorted([f"binaries/{native}/{model}.so", f"binaries/{added}/{model}.so"])


@pytest.mark.parametrize("version", ["2", "3"])
def test_fmpy_simulates_the_merged_uav_fmu(merged, version):
    r = simulate_fmu(str(merged[(version, "uav")]), stop_time=0.2, output_interval=0.01)
    assert r["time"][-1] == pytest.approx(0.2)
    assert len(r) >= 20
