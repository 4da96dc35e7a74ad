"""Segment tracks: exact geometry, mesh layout, closure check, channels, event keys, bad input."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lapsim.errors import InputError
from lapsim.track import Circuit, load_track, track_from_dict


def seg_track(segments, kind="open", **extra):
    return track_from_dict({"kind": kind, "segment": segments, **extra}, "t.toml")


STRAIGHT = {"type": "straight", "length": 10.0}


def arc(radius, angle, direction="left"):
    return {"type": "arc", "radius": radius, "angle_deg": angle, "direction": direction}


def test_mesh_nodes_on_segment_boundaries_and_exact_curvature():
    c = seg_track([{"type": "straight", "length": 10.2}, arc(5.0, 90.0, "right")], mesh=0.5)
    # ceil(10.2 / 0.5) = 21 equal steps, then ceil(7.854 / 0.5) = 16
    assert c.n == 21 + 16 + 1
    assert np.isclose(c.s[21], 10.2)
    assert np.all(c.curvature_interval[:21] == 0.0)
    assert np.allclose(c.curvature_interval[21:], -0.2)
    assert np.isclose(c.curvature_node[21], -0.1)          # mean of the one-sided values at the boundary
    assert np.isclose(c.x[-1], 15.2) and np.isclose(c.y[-1], -5.0)
    assert np.isclose(c.heading[-1], -math.pi / 2)
    assert np.allclose(np.diff(c.s)[:21], 10.2 / 21)


def test_circle_closes_and_has_the_exact_length():
    c = load_track("circle15")
    assert c.closed and isinstance(c, Circuit)
    assert math.isclose(c.length, 2 * math.pi * 15, rel_tol=1e-12)
    assert c.x[-1] == c.x[0] and c.y[-1] == c.y[0]
    assert np.allclose(c.curvature_interval, 1 / 15)


def test_closed_track_that_does_not_close_names_the_gap():
    with pytest.raises(InputError) as info:
        seg_track([STRAIGHT, arc(10.0, 180.0), STRAIGHT, arc(10.0, 170.0)], kind="closed")
    msg = str(info.value)
    assert "segment" in msg and " m from the start" in msg and "-10.000 deg" in msg and "\n" not in msg


def test_closed_track_with_position_gap_only():
    with pytest.raises(InputError, match=r"ends 1\.000 m from the start"):
        seg_track([{"type": "straight", "length": 11.0}, arc(10.0, 180.0), STRAIGHT, arc(10.0, 180.0)],
                  kind="closed")


def test_bundled_autocross_and_endurance_follow_the_rules():
    auto = load_track("autocross")
    assert not auto.closed and auto.standing_start and 750 < auto.length < 850
    assert np.all(auto.width_left + auto.width_right >= 3.5)
    radii = 1 / np.abs(auto.curvature_interval[auto.curvature_interval != 0])
    assert radii.min() >= 4.5 - 1e-9                          # hairpin centreline: outside dia >= 9 m
    endu = load_track("endurance")
    assert endu.closed and not endu.standing_start and 850 < endu.length < 1000
    assert endu.laps * endu.length > 21_000 and endu.stints == 2 and endu.excluded_laps == (13,)
    assert np.all(endu.width_left + endu.width_right >= 4.5)
    for track, limit in ((auto, 45.0), (endu, 77.0)):
        straight = np.concatenate(([0], (track.curvature_interval == 0).astype(int), [0]))
        edges = np.flatnonzero(np.diff(straight))
        lengths = track.s[edges[1::2]] - track.s[edges[0::2]]
        assert lengths.max() <= limit + 1e-9


def test_mirrored_swaps_sides():
    c = seg_track([STRAIGHT, arc(10.0, 90.0, "left")], width=4.0)
    m = c.mirrored()
    assert np.allclose(m.curvature_interval, -c.curvature_interval)
    assert np.allclose(m.y, -c.y)


def test_event_keys_and_defaults():
    c = seg_track([STRAIGHT, arc(10.0, 180.0), STRAIGHT, arc(10.0, 180.0)], kind="closed", laps=22, stints=2,
                  sectors=[20.0])
    assert c.excluded_laps == (12,) and c.laps == 22 and c.sectors == (20.0,)
    assert not c.standing_start
    assert np.all(np.isnan(c.width_left))
    assert seg_track([STRAIGHT]).standing_start


def test_channels_constant_and_tables():
    c = seg_track([STRAIGHT, arc(10.0, 180.0), STRAIGHT, arc(10.0, 180.0)], kind="closed", grip=0.8,
                  elevation={"s": [0.0, 40.0], "value": [0.0, 2.0]}, banking_deg={"s": [0.0], "value": [5.0]})
    assert np.all(c.grip == 0.8)
    assert np.allclose(c.banking, math.radians(5.0))
    assert c.elevation[0] == 0.0 and np.isclose(np.interp(20.0, c.s, c.elevation), 1.0)
    # periodic: between the last station (40 m) and the lap end the value returns towards the first
    assert c.elevation[-1] == c.elevation[0]


@pytest.mark.parametrize("segments, extra, key, words", [
    ([{"type": "straight"}], {}, "segment[0].length", "missing"),
    ([{"type": "straigth", "length": 3}], {}, "segment[0].type", 'did you mean "straight"'),
    ([{"type": "straight", "length": 3, "radius": 2}], {}, "segment[0].radius", "unknown key"),
    ([STRAIGHT, arc(-3.0, 90)], {}, "segment[1].radius", "out of range"),
    ([STRAIGHT, {"type": "arc", "radius": 5, "angle_deg": 90, "direction": "up"}], {}, "segment[1].direction",
     "allowed"),
    ([STRAIGHT], {"mesch": 0.5}, "mesch", 'did you mean "mesh"'),
    ([STRAIGHT], {"laps": 3}, "laps", "open track"),
    ([STRAIGHT], {"sectors": [5.0, 4.0]}, "sectors[1]", "strictly increasing"),
    ([STRAIGHT], {"grip": {"s": [0.0, 1.0], "value": [1.0]}}, "grip.value", "must match"),
    ([STRAIGHT], {"format": "cones-yaml"}, "format", "only applies"),
    ([], {}, "segment", "at least one"),
])
def test_bad_segment_input(segments, extra, key, words):
    with pytest.raises(InputError) as info:
        seg_track(segments, **extra)
    assert info.value.key == key and words in str(info.value) and str(info.value).startswith("t.toml: ")


def test_geometry_needs_exactly_one_source():
    with pytest.raises(InputError, match="either"):
        track_from_dict({"kind": "open"}, "t.toml")


def test_mesh_override():
    assert load_track("circle15", mesh=0.1).n == math.ceil(2 * math.pi * 15 / 0.1) + 1


segment_st = st.one_of(
    st.builds(lambda L: {"type": "straight", "length": L}, st.floats(0.05, 200.0)),
    st.builds(lambda r, a, d: {"type": "arc", "radius": r, "angle_deg": a, "direction": d},
              st.floats(1.0, 100.0), st.floats(1.0, 270.0), st.sampled_from(["left", "right"])))


@settings(max_examples=60, deadline=None)
@given(st.lists(segment_st, min_size=1, max_size=8), st.floats(0.1, 2.0))
def test_property_total_length_is_conserved(segments, mesh):
    c = seg_track(segments, mesh=mesh)
    expected = sum(s["length"] if s["type"] == "straight" else s["radius"] * math.radians(s["angle_deg"])
                   for s in segments)
    assert math.isclose(c.length, expected, rel_tol=1e-9)
    assert np.all(np.diff(c.s) <= mesh + 1e-9) and np.all(np.diff(c.s) > 0)
    # the path is continuous: chord lengths never exceed the arc length of their interval
    chords = np.hypot(np.diff(c.x), np.diff(c.y))
    assert np.all(chords <= np.diff(c.s) * (1 + 1e-9))


@settings(max_examples=40, deadline=None)
@given(st.floats(2.0, 80.0), st.lists(st.floats(0.05, 1.0), min_size=1, max_size=6),
       st.sampled_from(["left", "right"]), st.floats(0.2, 1.5))
def test_property_circle_split_into_arcs_closes(radius, weights, direction, mesh):
    total = sum(weights)
    angles = [360.0 * w / total for w in weights]
    c = seg_track([arc(radius, a, direction) for a in angles], kind="closed", mesh=mesh)
    assert math.isclose(c.length, 2 * math.pi * radius, rel_tol=1e-9)
    assert np.allclose(np.abs(c.curvature_interval), 1 / radius)
