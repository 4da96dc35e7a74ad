"""Acceleration and skid pad track files: bundled files, defaults and bad input."""

import math

import pytest

from lapsim.errors import InputError
from lapsim.track import AccelerationTrack, SkidpadTrack, load_track, track_from_dict


def test_bundled_acceleration():
    track = load_track("acceleration")
    assert isinstance(track, AccelerationTrack)
    assert track.length == 75.0 and track.staging == 0.3


def test_bundled_skidpad():
    track = load_track("skidpad")
    assert isinstance(track, SkidpadTrack)
    assert track.radius == 9.125
    assert math.isclose(track.lap_length, 57.33, abs_tol=0.01)


def test_defaults_when_keys_absent():
    assert track_from_dict({"kind": "acceleration"}).length == 75.0
    assert track_from_dict({"kind": "acceleration"}).staging == 0.3
    assert track_from_dict({"kind": "skidpad"}).radius == 9.125


def test_tighter_skidpad_line(tmp_path):
    f = tmp_path / "tight.toml"
    f.write_text('kind = "skidpad"\nradius = 8.75\n')
    track = load_track(f)
    assert track.radius == 8.75 and track.name == "tight"


@pytest.mark.parametrize("data, key, words", [
    ({"kind": "skidpad", "radius": 12.0}, "radius", "7.625"),
    ({"kind": "skidpad", "radius": "9"}, "radius", "expected a number"),
    ({"kind": "acceleration", "lenght": 75}, "lenght", 'did you mean "length"'),
    ({"kind": "acceleration", "length": -1}, "length", "out of range"),
    ({"kind": "sprint"}, "kind", "allowed"),
    ({}, "kind", "missing"),
])
def test_bad_input_is_one_line(data, key, words):
    with pytest.raises(InputError) as info:
        track_from_dict(data, "bad.toml")
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith("bad.toml: ") and words in msg
    assert info.value.key == key


def test_bad_toml_and_missing_file(tmp_path):
    f = tmp_path / "broken.toml"
    f.write_text("kind = \n")
    with pytest.raises(InputError, match="not valid TOML"):
        load_track(f)
    with pytest.raises(InputError, match="bundled"):
        load_track("no-such-track")


def test_event_tracks_as_circuits():
    import numpy as np

    acc = load_track("acceleration").as_circuit(mesh=0.1)
    assert not acc.closed and acc.standing_start and math.isclose(acc.length, 75.3)
    pad = load_track("skidpad").as_circuit(direction="left")
    assert pad.closed and math.isclose(pad.length, 2 * math.pi * 9.125)
    assert np.allclose(pad.curvature_interval, 1 / 9.125)
    assert np.allclose(load_track("skidpad").as_circuit().curvature_interval, -1 / 9.125)
