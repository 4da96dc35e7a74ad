"""Result files: atomic writes, byte reproducibility, metadata round trip, no non-finite summaries."""

import json
import math
import os

import numpy as np
import pandas as pd
import pytest

from conftest import make_car
from lapsim.errors import SolverError
from lapsim.results import Result, read_result, write_result, write_table


def _result():
    trace = pd.DataFrame({"t_s": np.linspace(0, 1, 5), "v_mps": np.linspace(0, 10, 5)})
    return Result("acceleration", make_car(), {"time_s": 1.0, "trap_speed_mps": 10.0}, trace,
                  track={"name": "acceleration"})


def test_parquet_round_trip_and_metadata(tmp_path):
    path = write_result(_result(), tmp_path / "r.parquet")
    trace, meta = read_result(path)
    assert list(trace.columns) == ["t_s", "v_mps"]
    assert meta["event"] == "acceleration" and meta["car"] == "testcar"
    assert meta["summary"]["time_s"] == 1.0 and meta["summary"]["event"] == "acceleration"
    assert meta["car_sha256"] == make_car().sha256()
    assert meta["parameters"]["mass"]["total"] == 250.0
    assert "lapsim_version" in meta and meta["track"]["name"] == "acceleration"


def test_same_input_byte_identical(tmp_path):
    a = write_result(_result(), tmp_path / "a.parquet").read_bytes()
    b = write_result(_result(), tmp_path / "b.parquet").read_bytes()
    assert a == b


def test_csv_with_sidecar(tmp_path):
    path = write_result(_result(), tmp_path / "r.csv", fmt="csv")
    assert pd.read_csv(path).shape == (5, 2)
    meta = json.loads((tmp_path / "r.csv.json").read_text())
    assert meta["summary"]["trap_speed_mps"] == 10.0


def test_atomic_write_leaves_old_file_on_failure(tmp_path):
    path = tmp_path / "r.parquet"
    write_result(_result(), path)
    before = path.read_bytes()

    with pytest.raises(Exception):
        write_table(pd.DataFrame({"x": [object()]}), {"a": 1}, path)  # pyarrow cannot convert
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["r.parquet"]  # no temp files left behind


def test_non_finite_summary_is_a_solver_error():
    with pytest.raises(SolverError, match="not finite"):
        Result("skidpad", make_car(), {"time_s": math.nan})
    with pytest.raises(SolverError):
        Result("skidpad", make_car(), {"ay_g": 1.0})  # time_s is part of the contract


def test_numpy_scalars_become_python():
    r = Result("skidpad", make_car(), {"time_s": np.float64(5.0), "n": np.int64(3)})
    assert type(r.summary["time_s"]) is float and type(r.summary["n"]) is int
    json.dumps(r.summary)


def test_written_files_have_normal_permissions(tmp_path):
    """mkstemp makes 0600 files; results must be readable like any file the user writes (umask applies)."""
    import stat

    from lapsim.results.io import _UMASK

    path = write_result(_result(), tmp_path / "r.parquet")
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~_UMASK
