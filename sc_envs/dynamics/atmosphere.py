"""Static Harris-Priester atmospheric density rho(h) with its exact altitude derivative.

The thesis (Sec. 2.2, after (2.33)) names Harris-Priester [3] as a common density model for
the drag acceleration (2.33). We use its density table for mean solar activity as tabulated
in O. Montenbruck and E. Gill, *Satellite Orbits: Models, Methods and Applications*,
Springer 2000, Sec. 3.5.2 (the Harris-Priester density model), Table 3.8: heights 100-1000
km, minimum (antapex) and maximum (apex) density for mean solar activity in g/km^3, stored
here in kg/m^3 (1 g/km^3 = 1e-12 kg/m^3).

Simplification (documented choice): the diurnal bulge of the modified model,
rho = rho_min + (rho_max - rho_min) cos^n(psi/2), is replaced by its average over the
sphere. For n = 2 that average of cos^2(psi/2) = (1 + cos psi)/2 is exactly 1/2, so the
default table is the mean of the minimum and maximum columns. The blend weight is a
keyword argument (``max_weight``; 1/3 is the sphere average for n = 4). The density is thus
a function of altitude only, as (C.75) assumes.

Between table heights the blended density is interpolated exponentially (as in
Montenbruck & Gill), i.e. it is piecewise exponential, continuous, strictly decreasing,
with derivative drho/dh = -rho / H_i inside layer i (H_i the layer's scale height). The
derivative jumps at the table heights; there we return the derivative of the layer above
(one-sided). Below 100 km and above 1000 km the nearest layer's exponential is continued,
so rho stays positive, continuous and differentiable for any altitude.

Altitude is geometric height above a spherical Earth, h = ||r|| - R_EARTH_M (see
``sc_envs.dynamics.orbital.drag_accel``).

Notation:
    h      altitude [m]
    rho    atmospheric density [kg/m^3]
    H_i    scale height of table layer i [m], H_i = (h_{i+1} - h_i) / ln(rho_i / rho_{i+1})
    w      weight of the maximum-density column, rho_i = (1 - w) rho_min,i + w rho_max,i [-]
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

__all__ = [
    "DEFAULT_MAX_WEIGHT",
    "HARRIS_PRIESTER_ALTITUDE_M",
    "HARRIS_PRIESTER_RHO_MAX_KG_M3",
    "HARRIS_PRIESTER_RHO_MIN_KG_M3",
    "density_and_derivative",
    "density_kg_m3",
]

# Montenbruck & Gill (2000), Table 3.8: altitude [km], rho_min, rho_max [g/km^3].
_TABLE_3_8 = np.array(
    [
        [100.0, 497400.0, 497400.0],
        [120.0, 24900.0, 24900.0],
        [130.0, 8377.0, 8710.0],
        [140.0, 3899.0, 4059.0],
        [150.0, 2122.0, 2215.0],
        [160.0, 1263.0, 1344.0],
        [170.0, 800.8, 875.8],
        [180.0, 528.3, 601.0],
        [190.0, 361.7, 429.7],
        [200.0, 255.7, 316.2],
        [210.0, 183.9, 239.6],
        [220.0, 134.1, 185.3],
        [230.0, 99.49, 145.5],
        [240.0, 74.88, 115.7],
        [250.0, 57.09, 93.08],
        [260.0, 44.03, 75.55],
        [270.0, 34.30, 61.82],
        [280.0, 26.97, 50.95],
        [290.0, 21.39, 42.26],
        [300.0, 17.08, 35.26],
        [320.0, 10.99, 25.11],
        [340.0, 7.214, 18.19],
        [360.0, 4.824, 13.37],
        [380.0, 3.274, 9.955],
        [400.0, 2.249, 7.492],
        [420.0, 1.558, 5.684],
        [440.0, 1.091, 4.355],
        [460.0, 0.7701, 3.362],
        [480.0, 0.5474, 2.612],
        [500.0, 0.3916, 2.042],
        [520.0, 0.2819, 1.605],
        [540.0, 0.2042, 1.267],
        [560.0, 0.1488, 1.005],
        [580.0, 0.1092, 0.7997],
        [600.0, 0.08070, 0.6390],
        [620.0, 0.06012, 0.5123],
        [640.0, 0.04519, 0.4121],
        [660.0, 0.03430, 0.3325],
        [680.0, 0.02632, 0.2691],
        [700.0, 0.02043, 0.2185],
        [720.0, 0.01607, 0.1779],
        [740.0, 0.01281, 0.1452],
        [760.0, 0.01036, 0.1190],
        [780.0, 0.008496, 0.09776],
        [800.0, 0.007069, 0.08059],
        [840.0, 0.004680, 0.05741],
        [880.0, 0.003200, 0.04210],
        [920.0, 0.002210, 0.03130],
        [960.0, 0.001560, 0.02360],
        [1000.0, 0.001150, 0.01810],
    ]
)

#: Table heights h_i [m] (Montenbruck & Gill 2000, Table 3.8).
HARRIS_PRIESTER_ALTITUDE_M = _TABLE_3_8[:, 0] * 1e3
#: Minimum (antapex) density at the table heights [kg/m^3].
HARRIS_PRIESTER_RHO_MIN_KG_M3 = _TABLE_3_8[:, 1] * 1e-12
#: Maximum (apex) density at the table heights [kg/m^3].
HARRIS_PRIESTER_RHO_MAX_KG_M3 = _TABLE_3_8[:, 2] * 1e-12
for _arr in (HARRIS_PRIESTER_ALTITUDE_M, HARRIS_PRIESTER_RHO_MIN_KG_M3,
             HARRIS_PRIESTER_RHO_MAX_KG_M3):
    _arr.setflags(write=False)

#: Default weight of the maximum column: sphere average of cos^2(psi/2), i.e. n = 2.
DEFAULT_MAX_WEIGHT = 0.5


@lru_cache(maxsize=16)
def _layers(max_weight: float) -> tuple[np.ndarray, np.ndarray]:
    """Blended node densities rho_i [kg/m^3] and layer scale heights H_i [m] for weight w."""
    if not 0.0 <= max_weight <= 1.0:
        raise ValueError(f"density: max_weight must lie in [0, 1], got {max_weight!r}")
    rho_nodes = ((1.0 - max_weight) * HARRIS_PRIESTER_RHO_MIN_KG_M3
                 + max_weight * HARRIS_PRIESTER_RHO_MAX_KG_M3)
    scale_heights = np.diff(HARRIS_PRIESTER_ALTITUDE_M) / np.log(rho_nodes[:-1] / rho_nodes[1:])
    rho_nodes.setflags(write=False)
    scale_heights.setflags(write=False)
    return rho_nodes, scale_heights


def density_and_derivative(
    altitude_m, *, max_weight: float = DEFAULT_MAX_WEIGHT
) -> tuple[np.ndarray, np.ndarray]:
    """Density rho(h) and its exact derivative drho/dh, static Harris-Priester (see module).

    Args:
        altitude_m: altitude h above the spherical Earth [m], any shape.
        max_weight: weight w of the maximum-density column [-], in [0, 1]; default 1/2,
            the sphere average of the n = 2 diurnal bulge.

    Returns:
        (rho [kg/m^3], drho_dh [kg/m^4]), each with the shape of ``altitude_m``. At a table
        height the derivative is that of the layer above it.
    """
    h = np.asarray(altitude_m, dtype=np.float64)
    rho_nodes, scale_heights = _layers(float(max_weight))
    # Layer index: h_i <= h < h_{i+1}; outside the table the end layers are continued.
    layer = np.searchsorted(HARRIS_PRIESTER_ALTITUDE_M, h, side="right") - 1
    layer = np.minimum(np.maximum(layer, 0), scale_heights.size - 1)
    scale_height = scale_heights[layer]
    rho = rho_nodes[layer] * np.exp(-(h - HARRIS_PRIESTER_ALTITUDE_M[layer]) / scale_height)
    return rho, -rho / scale_height


def density_kg_m3(altitude_m, *, max_weight: float = DEFAULT_MAX_WEIGHT) -> np.ndarray:
    """Density rho(h) [kg/m^3] at altitude h [m] (static Harris-Priester, see module)."""
    return density_and_derivative(altitude_m, max_weight=max_weight)[0]
