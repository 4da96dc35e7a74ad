"""Racing-line benchmarks: the minimum-curvature line of a ~1 km closed track at 0.5 m (target <= 1 s); the
minimum-time line (optimal control, the extra ``lapsim[ocp]``) of the bundled autocross at 0.5 m with the fst05e
GGV (target <= 20 s; two timed runs, no warm-up: each is tens of seconds)."""

from pathlib import Path

from lapsim.line import min_curvature_line
from lapsim.track import load_track, track_from_dict

_ROOT = Path(__file__).resolve().parents[1]

#: A ~1 km closed segment track, 4.5 m wide (FSAE D.12 endurance minimum): four R = 20 m corners, an S-bend on
#: each long side and a pair of R = 5 m hairpins on each short side (opposite sides identical, so it closes).
_S_BEND = [{"type": "arc", "radius": 15, "angle_deg": 45, "direction": "right"},
           {"type": "arc", "radius": 15, "angle_deg": 90, "direction": "left"},
           {"type": "arc", "radius": 15, "angle_deg": 45, "direction": "right"}]
_HAIRPINS = [{"type": "arc", "radius": 5, "angle_deg": 180, "direction": "left"},
             {"type": "straight", "length": 30},
             {"type": "arc", "radius": 5, "angle_deg": 180, "direction": "right"}]
_CORNER = [{"type": "arc", "radius": 20, "angle_deg": 90, "direction": "left"}]
_LONG = [{"type": "straight", "length": 80}] + _S_BEND + [{"type": "straight", "length": 100}]
_SHORT = [{"type": "straight", "length": 60}] + _HAIRPINS + [{"type": "straight", "length": 60}]
_KM_TRACK = {"kind": "closed", "name": "km", "width": 4.5, "mesh": 0.5,
             "segment": 2 * (_LONG + _CORNER + _SHORT + _CORNER)}


def km_track():
    """The benchmark track (closure is checked by the loader)."""
    return track_from_dict(_KM_TRACK)


def cases():
    km = km_track()
    ax = load_track(_ROOT / "tracks" / "autocross.toml")
    out = [
        (f"min_curvature_{km.length:.0f}m_closed_0.5m", lambda: min_curvature_line(km, 0.6, 0.2)),
        (f"min_curvature_autocross_{ax.length:.0f}m_0.5m", lambda: min_curvature_line(ax, 0.6, 0.2)),
    ]
    try:
        import casadi  # noqa: F401
    except ImportError:
        return out      # the min-time line needs the optional extra
    from lapsim.config.loader import load_car
    from lapsim.line import apply_line
    from lapsim.solvers.ggv import car_ggv

    car = load_car(_ROOT / "cars" / "fst05e.toml")
    ggv = car_ggv(car)
    # what `lapsim run autocross fst05e --line min-time` does after the GGV: warm start, OCP, QSS timings
    out.append((f"min_time_autocross_{ax.length:.0f}m_0.5m_fst05e", lambda: apply_line(ax, "min-time", car, ggv), 2))
    return out
