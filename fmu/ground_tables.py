"""The ground's image in the FMU (docs/theory.md §7.5 and its FMU section): the maps of ``inflow_core.ground``
tabulated at build time over the disk's clearance and the normal's tilt, and their evaluation, which the C runtime
(fmu/runtime/ground.c) does with the same operations.

A ground plane at hub height h [R] with unit normal n (wind frame) has the tilt θ = angle(n, shaft), the tilt azimuth
φ = atan2(n_y, n_x) and the clearance c = h − sin θ of the disk's lowest point.  The maps are tabulated at φ = 0 (the
normal in the x–z plane, tilted toward +x), where the mirror symmetry y → −y decouples the sets (Δg_c and λ̄_g from
g_c alone, Δg_s from g_s alone: measured 1e-14 of the largest entry); another φ is the same ground turned about the
shaft, ψ → ψ − φ (ψ from the tail toward +y), so the harmonic pairs are rotated: Δg(φ) = S(−φ) M(c, θ) S(φ) g, with
S(δ) = ``reference.rotate_states``'s rotation by δ.  λ̄_g (m = 0) is not rotated.

Only the rows the FMUs use are tabulated: λ̄_g and the odd Galerkin coefficients Δg of harmonics m <= GROUND_MAX_M
(λ_0, λ_1c, λ_1s and the image's on-disk field that the disk grid and the rotor FMU's blades see, as the odd shapes
P̄_n^m(ν)/ν of those coefficients).  Nodes: GROUND_CLEARANCE_NODES clearances c_i equally spaced in u = ln c, and at
each GROUND_TILT_NODES tilts equally spaced in τ = ln(1 + θ/a_i)/ln(1 + θ_max/a_i), a_i = c_i + GROUND_TILT_OFFSET: at
a small clearance the hub height h = c + sin θ, hence the map, moves fastest with the first degrees of tilt (at
c = 0.26 R the mean of a hover state falls 15 % from 0° to 4°), which nodes equally spaced in θ follow badly.
Measured on hover and μ = 0.3 states of (4, 2), 9 nodes, the largest error over θ of the mean and the Δg rows, over
their largest value: 5.7e-3, 2.6e-3, 4.4e-4 at c = 0.26, 0.5, 1.1 R with nodes equally spaced in θ; 9.4e-4, 7.2e-4,
6.6e-4 in ln(1 + sin θ/c); 3.6e-4, 1.9e-4, 5.2e-5 in τ.  Interpolation: a 4-point Lagrange cubic in u (the stencil of
c's interval, shifted inward at the ends) and, on each of its four rows, one in that row's τ; the weights are
computed once per (c, θ), the map is their weighted sum (linear in the table), cached while (c, θ) stay the same.
The fade weight of GROUND_TAPER multiplies the result (the table holds the
maps of weight 1).  The interpolation's error against ``GroundInterference.maps`` is bounded in
tests/test_fmu_ground.py.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from inflow_core.ground import GROUND_MAX_TILT_DEG, GROUND_MIN_CLEARANCE, GROUND_TAPER, GroundGeometry
from inflow_core.model import FiniteStateModel

#: the tabulated rows: the odd Galerkin coefficients of harmonics m <= this (λ_0, λ_1c, λ_1s need m <= 1; the disk
#: grid's and the rotor FMU's blades' image field is these harmonics: the image's m = 2 content, 25 % of the largest
#: Δg row at 0.5 R clearance and 3 % at 1 R for (12, 8), is left out, and the table stays 1408 numbers a node)
GROUND_MAX_M = 1
#: clearance nodes, equally spaced in ln c from GROUND_MIN_CLEARANCE to the fade's end GROUND_TAPER[1] (no ground is
#: computed beyond a hub height of 10 R, so no clearance beyond it is needed)
GROUND_CLEARANCE_NODES = 24
#: tilt nodes per clearance, equally spaced in τ (module docstring) from 0 to GROUND_MAX_TILT_DEG
GROUND_TILT_NODES = 9
#: the offset a_i − c_i [R] of τ's scale (module docstring): 0.3 was the best of 0, 0.3 and 1 (the errors above)
GROUND_TILT_OFFSET = 0.3
#: the clearance range [R]
GROUND_CLEARANCE_RANGE = (GROUND_MIN_CLEARANCE, GROUND_TAPER[1])


def ground_rows(model: FiniteStateModel) -> tuple[list[int], list[int]]:
    """Indices (within each set) of the tabulated Δg rows: the odd states with m <= GROUND_MAX_M."""
    return ([i for i, (m, _) in enumerate(model.cos.states[: model.cos.n_odd]) if m <= GROUND_MAX_M],
            [i for i, (m, _) in enumerate(model.sin.states[: model.sin.n_odd]) if m <= GROUND_MAX_M])  # fmt: skip


def clearance_nodes() -> np.ndarray:
    """The clearance nodes' u = ln c."""
    lo, hi = (math.log(v) for v in GROUND_CLEARANCE_RANGE)
    return lo + (hi - lo) * np.arange(GROUND_CLEARANCE_NODES) / (GROUND_CLEARANCE_NODES - 1)


@functools.lru_cache(maxsize=4)
def ground_table(odd: int, even: int | None) -> np.ndarray:
    """(clearance nodes, tilt nodes, entries): per node the rows at φ = 0, flattened: λ̄_g on the cosine set's
    states, the tabulated Δg_c rows on them, the Δg_s rows on the sine set's (row major).  About 1 s per tilted
    node for (12, 8) in numpy (the in-plane field's vertical integrals), 0.05 s per level one."""
    model = FiniteStateModel(odd, even)
    gi = model.ground_interference()
    rows_c, rows_s = ground_rows(model)
    n_c = model.cos.size
    out = []
    for c_i, den in zip(*clearance_rows(), strict=True):
        per = []
        for k in range(GROUND_TILT_NODES):
            t = min((c_i + GROUND_TILT_OFFSET) * math.expm1(den * k / (GROUND_TILT_NODES - 1)), _MAX_TILT)
            s, c = math.sin(t), math.cos(t)
            geom = GroundGeometry(c_i + s, (s, 0.0, c), 0, 1.0)
            rc, rs, mean = gi.maps(geom)
            per.append(np.concatenate([mean[:n_c], rc[rows_c, :n_c].ravel(), rs[rows_s, n_c:].ravel()]))
        out.append(per)
    return np.array(out)


def ground_sizes(model: FiniteStateModel) -> tuple[int, int, int]:
    """(tabulated Δg_c rows, Δg_s rows, entries per node)."""
    rows_c, rows_s = ground_rows(model)
    return len(rows_c), len(rows_s), model.cos.size * (1 + len(rows_c)) + model.sin.size * len(rows_s)


def lagrange4(x: float, nodes) -> list[float]:
    """The weights of the cubic through four nodes at x (ground.c: lagrange4, the same products)."""
    w = []
    for j in range(4):
        v = 1.0
        for k in range(4):
            if k != j:
                v *= (x - nodes[k]) / (nodes[j] - nodes[k])
        w.append(v)
    return w


_MAX_TILT = math.radians(GROUND_MAX_TILT_DEG)


def clearance_rows() -> tuple[np.ndarray, np.ndarray]:
    """The node clearances c_i [R] and each row's τ scale ln(1 + θ_max/a_i) (T_GROUND_C, T_GROUND_TDEN)."""
    c = np.exp(clearance_nodes())
    return c, np.log1p(_MAX_TILT / (c + GROUND_TILT_OFFSET))


def stencil(t: float, count: int) -> tuple[int, list[float]]:
    """(first node, weights) of the 4-point cubic at t, in units of the spacing of ``count`` equally spaced nodes
    from 0: the stencil of t's interval and its two neighbours, shifted inward at the ends (ground.c: stencil)."""
    i = min(max(int(math.floor(t)) - 1, 0), count - 4)
    return i, lagrange4(t, [float(i + k) for k in range(4)])


def clearance_stencil(c: float) -> tuple[int, list[float]]:
    """The stencil in u = ln c (module docstring); c within the table's range."""
    lo, hi = (math.log(v) for v in GROUND_CLEARANCE_RANGE)
    return stencil((math.log(c) - lo) / ((hi - lo) / (GROUND_CLEARANCE_NODES - 1)), GROUND_CLEARANCE_NODES)


def tilt_stencil(tilt: float, c_row: float, den_row: float) -> tuple[int, list[float]]:
    """The stencil in τ on the row of clearance c_row (its scale den_row), tilt θ [rad]."""
    return stencil(math.log1p(tilt / (c_row + GROUND_TILT_OFFSET)) / den_row * (GROUND_TILT_NODES - 1),
                   GROUND_TILT_NODES)  # fmt: skip


class TabulatedGround:
    """The FMU's ground maps (module docstring), a drop-in for ``GroundInterference`` in the stepper and the steady
    state (``mean``, ``terms``): the oracle installs it on its model, so that the numpy core runs the C's maps."""

    def __init__(self, model: FiniteStateModel) -> None:
        self.model = model
        self.table = ground_table(model.truncation.odd, model.truncation.even)
        self.rows_c, self.rows_s = ground_rows(model)
        self.c_rows, self.den_rows = clearance_rows()
        self._key = None
        self._maps = None
        self.m_c = np.array([m for m, _ in model.cos.states])
        pair = []
        for m, n in model.cos.states:
            pair.append(model.sin.states.index((m, n)) if (m, n) in model.sin.states else -1)
        self.pair = pair

    def _geometry(self, geom: GroundGeometry) -> tuple[float, float, float]:
        """(c, θ, φ) of a validated geometry (ground.c: ground_geometry)."""
        nx, ny, nz = geom.normal
        lateral = math.hypot(nx, ny)
        tilt = math.atan2(lateral, nz)
        phi = math.atan2(ny, nx) if lateral > 0.0 else 0.0
        c = geom.height - lateral
        return min(max(c, GROUND_CLEARANCE_RANGE[0]), GROUND_CLEARANCE_RANGE[1]), tilt, phi

    def interpolated(self, c: float, tilt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(λ̄_g row on g_c, Δg_c rows on g_c, Δg_s rows on g_s) at φ = 0, weight 1 (ground.c: ground_interpolate)."""
        key = (c, tilt)
        if key != self._key:
            i, wu = clearance_stencil(c)
            acc = np.zeros(self.table.shape[2])
            for a in range(4):
                j, wt = tilt_stencil(tilt, float(self.c_rows[i + a]), float(self.den_rows[i + a]))
                for b in range(4):
                    acc = acc + (wu[a] * wt[b]) * self.table[i + a, j + b]
            n_c, n_s = self.model.cos.size, self.model.sin.size
            k_c, k_s = len(self.rows_c), len(self.rows_s)
            self._maps = (acc[:n_c], acc[n_c : n_c * (1 + k_c)].reshape(k_c, n_c),
                          acc[n_c * (1 + k_c) :].reshape(k_s, n_s))  # fmt: skip
            self._key = key
        return self._maps

    def _rotate(self, g_c, g_s, delta: float):
        """S(δ) of reference.rotate_states on the products (ground.c uses model.c's rotate_states)."""
        c, s = np.array(g_c, float), np.array(g_s, float)
        for i, m in enumerate(self.m_c):
            j = self.pair[i]
            if m == 0 or j < 0:
                continue
            a, b = g_c[i], g_s[j]
            cm, sm = math.cos(m * delta), math.sin(m * delta)
            c[i] = a * cm - b * sm
            s[j] = a * sm + b * cm
        return c, s

    def mean(self, g_c, g_s, geom: GroundGeometry) -> float:
        if not geom.active:
            return 0.0
        c, tilt, phi = self._geometry(geom)
        row = self.interpolated(c, tilt)[0]
        x_c = self._rotate(g_c, g_s, phi)[0] if phi != 0.0 else g_c
        return float(row @ x_c) * geom.weight

    def terms(self, g_c, g_s, geom: GroundGeometry) -> tuple[np.ndarray, np.ndarray, float]:
        n_c, n_s = self.model.cos.size, self.model.sin.size
        if not geom.active:
            return np.zeros(n_c), np.zeros(n_s), 0.0
        c, tilt, phi = self._geometry(geom)
        row, mc, ms = self.interpolated(c, tilt)
        x_c, x_s = self._rotate(g_c, g_s, phi) if phi != 0.0 else (g_c, g_s)
        d_c, d_s = np.zeros(n_c), np.zeros(n_s)
        d_c[self.rows_c] = mc @ x_c
        d_s[self.rows_s] = ms @ x_s
        if phi != 0.0:
            d_c, d_s = self._rotate(d_c, d_s, -phi)
        w = geom.weight
        return d_c * w, d_s * w, float(row @ x_c) * w


def odd_shape(m: int, n: int, r) -> np.ndarray:
    """P̄_n^m(ν)/ν at radii r < 1 (ν = sqrt(1 − r²)): the on-disk inflow shape whose pressure-weighted projection
    (docs/theory.md §7.5's Δg_k) is 1 on its own state and 0 on the other odd states of its m (∫₀¹ P̄_j^m P̄_n^m dν =
    δ_jn for n + j even), so Σ Δg_k shape_k trig(m_k ψ) is the field with the image's Galerkin coefficients."""
    from inflow_core.legendre import p_bar

    nu = np.sqrt(1.0 - np.asarray(r, dtype=float) ** 2)
    return p_bar(m, n, nu) / nu


def ground_shapes(model: FiniteStateModel, r, psi) -> tuple[list[int], np.ndarray]:
    """(state slots in [cos; sin], rows × points): the tabulated rows' shapes at points of radius r and azimuth ψ
    (the rotor's own azimuth from the tail, in the rotation direction)."""
    rows_c, rows_s = ground_rows(model)
    r, psi = np.asarray(r, dtype=float), np.asarray(psi, dtype=float)
    slots, out = [], []
    for i in rows_c:
        m, n = model.cos.states[i]
        slots.append(i)
        out.append(odd_shape(m, n, r) * np.cos(m * psi))
    for i in rows_s:
        m, n = model.sin.states[i]
        slots.append(model.cos.size + i)
        out.append(odd_shape(m, n, r) * np.sin(m * psi))
    return slots, np.array(out).reshape(len(slots), r.size)


def ground_constants(spec) -> tuple[dict, dict]:
    """config.h's sizes and constants of the ground (ground.c)."""
    from inflow_core.ground import UNIT_TOLERANCE

    model = FiniteStateModel(spec.odd, spec.even)
    k_c, k_s, entries = ground_sizes(model)
    ints = {"G_NU": GROUND_CLEARANCE_NODES, "G_NT": GROUND_TILT_NODES, "G_RC": k_c, "G_RS": k_s,
            "G_ENTRIES": entries}  # fmt: skip
    doubles = {"GROUND_UNIT_TOLERANCE": UNIT_TOLERANCE, "GROUND_MAX_TILT": math.radians(GROUND_MAX_TILT_DEG),
               "GROUND_COS_MAX_TILT": math.cos(math.radians(GROUND_MAX_TILT_DEG)),
               "GROUND_MIN_CLEARANCE": GROUND_CLEARANCE_RANGE[0], "GROUND_CLEARANCE_MAX": GROUND_CLEARANCE_RANGE[1],
               "GROUND_TAPER0": GROUND_TAPER[0], "GROUND_TAPER1": GROUND_TAPER[1],
               "GROUND_TILT_OFFSET": GROUND_TILT_OFFSET}  # fmt: skip
    return ints, doubles


def ground_c_tables(spec) -> dict[str, np.ndarray]:
    """model_data.c's ground tables: the maps at the nodes, the tabulated rows, and the image's shapes at the disk
    grid (hub azimuth = the model's ψ after the outputs' mirror) and, for a rotor FMU, at the blade elements (per
    unit cos mψ or sin mψ, as rotor_tables.element_inflow_map)."""
    from .generate import grid_azimuths, grid_radii

    model = FiniteStateModel(spec.odd, spec.even)
    rows_c, rows_s = ground_rows(model)
    r = np.repeat(grid_radii(spec.grid_radii), spec.grid_azimuths)
    psi = np.tile(grid_azimuths(spec.grid_azimuths), spec.grid_radii)
    slots, grid = ground_shapes(model, r, psi)
    c_rows, den_rows = clearance_rows()
    t = {"T_GROUND": ground_table(spec.odd, spec.even).ravel(), "T_GROUND_C": c_rows, "T_GROUND_TDEN": den_rows,
         "T_GROUND_ROWS_C": np.array(rows_c, dtype=np.int32),
         "T_GROUND_ROWS_S": np.array(rows_s or [0], dtype=np.int32),
         "T_GROUND_SLOT": np.array(slots, dtype=np.int32), "T_GROUND_GRID": grid.ravel()}  # fmt: skip
    if spec.rotor is not None:
        states = model.cos.states + model.sin.states
        r_e = spec.rotor.element_radii()
        t["T_GROUND_ELEM"] = np.array([odd_shape(*states[s], r_e) for s in slots]).ravel()  # the radial parts
        t["T_GROUND_M"] = np.array([states[s][0] for s in slots], dtype=np.int32)
    return t


#: the low-clearance small-tilt cases of ``interpolation_error`` (clearance [R], tilt [deg], tilt azimuth [rad]),
#: where the map moves fastest with the tilt, and a large tilt near the ground
HARD_CASES = ((0.315, 4.3, -2.67), (0.323, 41.4, 0.0), (0.373, 57.7, -2.65), (0.26, 2.0, 1.0), (0.26, 8.0, 0.5))


def interpolation_error(odd: int, even: int | None, n_random: int = 25, seed: int = 2) -> tuple[float, float]:
    """The tables against ``GroundInterference.maps`` on steady states of hover and of μ = 0.1 and 0.3 with hub
    moments (C_T = 0.006), over HARD_CASES and ``n_random`` random clearances 0.25-7 R, tilts 0-60° and tilt
    azimuths: (the largest error of the tabulated Δg rows over their largest value, the largest relative error of
    λ̄_g).  ``python -m rotor_inflow_fmu.ground_tables ODD EVEN`` prints it (docs/theory.md §7.5)."""
    from inflow_core.ground import ground_geometry

    model = FiniteStateModel(odd, even)
    exact, table = model.ground_interference(), TabulatedGround(model)
    rows_c, rows_s = ground_rows(model)
    states = []
    for mu, cmx, cmy in ((0.0, 0.0, 0.0), (0.1, 2e-5, -3e-5), (0.3, 1e-4, 1e-4)):
        tc, ts = model.tau_from_rotor_coefficients(0.006, cmx, cmy)
        a_c, a_s, _, _ = model.steady_rotor(tc, ts, mu, 0.0)
        states.append((model.cos.M_NH @ a_c, model.sin.M_NH @ a_s))
    rng = np.random.default_rng(seed)
    cases = list(HARD_CASES) + [(math.exp(rng.uniform(math.log(0.25), math.log(7.0))), rng.uniform(0, 60),
                                 rng.uniform(-3, 3)) for _ in range(n_random)]  # fmt: skip
    worst = worst_mean = 0.0
    for c, tilt_deg, phi in cases:
        t = math.radians(tilt_deg)
        geom = ground_geometry(c + math.sin(t), (math.sin(t) * math.cos(phi), math.sin(t) * math.sin(phi), math.cos(t)))
        for g_c, g_s in states:
            ex, ta = exact.terms(g_c, g_s, geom), table.terms(g_c, g_s, geom)
            scale = max(np.abs(ex[0][rows_c]).max(), np.abs(ex[1][rows_s]).max())
            worst = max(worst, np.abs(ex[0][rows_c] - ta[0][rows_c]).max() / scale,
                        np.abs(ex[1][rows_s] - ta[1][rows_s]).max() / scale)  # fmt: skip
            worst_mean = max(worst_mean, abs(ex[2] - ta[2]) / abs(ex[2]))
    return worst, worst_mean


if __name__ == "__main__":
    import sys

    args = sys.argv[1:] or ["12", "8"]
    rows, mean = interpolation_error(int(args[0]), None if args[1] == "none" else int(args[1]))
    print(f"({args[0]}, {args[1]}): tabulated rows {rows:.2g} of their largest, mean {mean:.2g} relative")
