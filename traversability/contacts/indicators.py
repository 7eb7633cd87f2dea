"""The five contact indicators, their orientation signs and the map's fusion weights.

Paper, Sec. III-A (Eq. paper_property_vector) orders the indicators as planar foot slip,
mean normal ground-reaction force, traction index, cost of transport and touchdown
loading rate; Sec. III-C orients them with the sign vector (-1, +1, +1, -1, +1) so that a
larger oriented value means better traversability; Sec. III-E fuses the property scores
with the weights ``W_SIM`` (simulation) or ``W_REAL`` (hardware).
"""

from __future__ import annotations

#: indicator names, in the order of every (..., 5) array in this package
INDICATORS: tuple[str, ...] = (
    "planar_slip_m",
    "mean_normal_grf_n",
    "traction_index",
    "cost_of_transport",
    "loading_rate_n_per_s",
)

#: number of indicators
N_INDICATORS: int = len(INDICATORS)

#: orientation so that larger oriented values are more traversable (Sec. III-C)
SIGNS: tuple[int, ...] = (-1, +1, +1, -1, +1)

#: fusion weights w_p for tau in simulation and on hardware (Sec. III-E)
W_SIM: tuple[float, ...] = (0.5, 0.0, 0.5, 0.0, 0.0)
W_REAL: tuple[float, ...] = (0.4, 0.05, 0.1, 0.05, 0.3)

#: human-readable labels with units, as in the paper's Table I
LABELS: tuple[str, ...] = (
    "Planar foot slip (m)",
    "Normal GRF (N)",
    "Traction index (-)",
    "CoT (-)",
    "Loading rate (N/s)",
)

#: indicators that carry terrain information in a rigid simulator (the paper's Table I, Sim.)
INFORMATIVE_SIM: tuple[str, ...] = ("planar_slip_m", "traction_index")

#: slip alone: for simulators where the traction index is not oriented as the paper assumes
#: (in ours the controller demands more tangential force on slippery ground)
W_SLIP: tuple[float, ...] = (1.0, 0.0, 0.0, 0.0, 0.0)

#: named fusion-weight presets accepted by the command line
WEIGHT_PRESETS: dict[str, tuple[float, ...]] = {"sim": W_SIM, "real": W_REAL, "slip": W_SLIP}


def parse_weights(text: str) -> tuple[float, ...]:
    """A preset name (``sim``, ``real``, ``slip``) or five comma-separated non-negative weights."""
    if text in WEIGHT_PRESETS:
        return WEIGHT_PRESETS[text]
    try:
        w = tuple(float(v) for v in text.split(","))
    except ValueError:
        w = ()
    if len(w) != N_INDICATORS or any(not v >= 0 for v in w) or sum(w) <= 0:
        raise ValueError(
            f"weights {text!r}: give a preset ({', '.join(WEIGHT_PRESETS)}) or "
            f"{N_INDICATORS} comma-separated non-negative numbers with a positive sum"
        )
    return w
