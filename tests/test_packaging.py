"""The wheel ships the bundled cars, tracks and tires (so bare names work after `pip install .`)."""

import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_wheel_contains_bundled_data(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                           "-w", str(tmp_path), str(ROOT)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    wheel = next(tmp_path.glob("lapsim-*.whl"))
    names = set(zipfile.ZipFile(wheel).namelist())
    for kind, pattern in (("cars", "*.toml"), ("tracks", "*.toml"), ("tires", "*.tir")):
        for f in (ROOT / kind).glob(pattern):
            assert f"lapsim/_bundled/{kind}/{f.name}" in names, f"{kind}/{f.name} missing from the wheel"
    assert "lapsim/cli/main.py" in names


def test_bundled_names_resolve():
    from lapsim.bundled import list_bundled, resolve

    cars = list_bundled("cars")
    assert {p.stem for p in cars} >= {"fst05e", "fsae-combustion", "losi-5t"}
    assert resolve("fst05e", "cars") == next(p for p in cars if p.stem == "fst05e")
