"""lapsim ggv: long-format Parquet/CSV, TUM one-row-per-speed file, --json, --no-write, --plot."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[2]


def _run(*args, cwd):
    return subprocess.run([sys.executable, "-m", "lapsim.cli.main", "ggv", *args], capture_output=True, text=True,
                          cwd=cwd)


def test_ggv_formats_and_plot(tmp_path):
    p = _run("fst05e", "--speeds", "6", "--levels", "5", "--out", str(tmp_path / "g.parquet"), "--json",
             "--plot", str(tmp_path / "g.png"), cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    s = json.loads(p.stdout)
    n = s["n_speeds"]            # the 6 base speeds and the refinement's nodes for ay_max (docs/physics-lap.md)
    assert s["car"] == "fst05e" and 6 < n <= 6 + 3 * 4 * 6 and s["n_levels"] == 5
    df = pd.read_parquet(tmp_path / "g.parquet")
    assert list(df.columns) == ["speed_mps", "ay_mps2", "ax_max_mps2", "ax_min_mps2"] and len(df) == 5 * n
    assert (df["ax_min_mps2"] <= 0).all() and (tmp_path / "g.png").stat().st_size > 1000
    p = _run("fst05e", "--speeds", "6", "--format", "tum-ggv", "--out", str(tmp_path / "t.csv"), cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    text = (tmp_path / "t.csv").read_text().splitlines()
    assert text[0] == "# v_mps, ax_max_mps2, ay_max_mps2"            # TUM's header (ax_max_machines.csv beside it)
    tab = np.loadtxt(tmp_path / "t.csv", delimiter=",", comments="#")
    assert tab.shape == (n, 3)
    assert np.allclose(tab[:, 0], np.unique(df["speed_mps"]))
    assert np.allclose(tab[:, 2], df.groupby("speed_mps")["ay_mps2"].max().to_numpy())
    p = _run("fst05e", "--speeds", "6", "--format", "csv", "--no-write", cwd=tmp_path)
    assert p.returncode == 0 and not list(tmp_path.glob("fst05e-ggv*"))


def test_ggv_bad_input_exit_2(tmp_path):
    p = _run("fst05e", "--v-min", "-1", cwd=tmp_path)
    assert p.returncode == 2 and "v-min" in p.stderr and "Traceback" not in p.stderr
