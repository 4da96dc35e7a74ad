"""Property tests of the racing line on random segment tracks: bounds always hold, the line is finite."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lapsim.line import min_curvature_line
from lapsim.track import track_from_dict

arc = st.fixed_dictionaries({"type": st.just("arc"), "radius": st.floats(6.0, 60.0),
                             "angle_deg": st.floats(10.0, 180.0), "direction": st.sampled_from(["left", "right"])})
straight = st.fixed_dictionaries({"type": st.just("straight"), "length": st.floats(2.0, 40.0)})


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(segments=st.lists(st.one_of(arc, straight), min_size=1, max_size=5), width=st.floats(3.0, 8.0),
       half_car=st.floats(0.2, 0.8), margin=st.floats(0.0, 0.3))
def test_offsets_within_bounds_and_line_finite(segments, width, half_car, margin):
    track = track_from_dict({"kind": "open", "width": width, "mesh": 1.0, "segment": segments})
    line = min_curvature_line(track, half_car, margin)
    usable = width / 2 - half_car - margin
    assert np.all(line.offset <= usable + 1e-9) and np.all(line.offset >= -usable - 1e-9)
    assert np.all(np.isfinite(line.curvature_node)) and np.all(np.isfinite(line.curvature_interval))
    assert np.all(np.diff(line.s) > 0) and np.isfinite(line.length)
    assert line.info["kappa2_integral"] <= line.info["kappa2_integral_centreline"] * 1.01 + 1e-9
