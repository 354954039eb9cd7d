"""Tables for the FMU's wake probes: points below the disk, by the adjoint theorem in the time domain.

THEORY 5.1, 5.2 and ``inflow_core.wake.RotorWake``: for a probe a below the disk (hub z > 0) with wake skew χ and
the upstream direction ê = (sin χ cos β_h, sin χ sin β_h, −cos χ) in the hub frame (β_h the wind's azimuth there),

    v(a, t) = v(b⁺, t − T) + v*(c⁺, t − T) − v*(d, t),   b = a + s ê (z = 0),  c = (−b_x, −b_y, 0),  d = −a,

with s = z/cos χ [R] and the convection delay T = s/(V_T Ω) [s] (V_T the total flow through the disk [ΩR]).  The
direct term uses the states at t − T, the adjoint terms the quasi-steady adjoint states of the loads,
Λ = M_NH⁻¹ L(χ) V⁻¹ S τ (THEORY 5.2, the load form chosen in ``inflow_core.wake.WakeHistory`` from the exact
solution).  The field at b and c moves with (χ, β_h): its rows (blend of THEORY 4.5 included, from the point's
wind-frame position) are tabulated on a grid of χ and β_h and interpolated bilinearly at run time; d is fixed, so
its four stacked rows (NH λ, MD λ, u, v) are blended at run time like an above-disk probe.  All rows act on hub-frame
states (those of ``FieldMap`` at hub points: a clockwise rotor's sine states mirrored), so the tables do not depend on
the rotation sense (the blend uses y² and |y| only).  The high-skew downstream solution is not included
(``RotorWake`` has it; the FMU's tables do not yet).  Skew above the grid's last node is held there and counted.
"""

from __future__ import annotations

import math

import numpy as np

from inflow_core.model import FiniteStateModel
from inflow_core.outputs import FieldMap

#: the b/c tables' skew nodes are equally spaced in tan χ, from 0 to tan 85° (the adjoint theorem needs χ < 90°;
#: held above): the foot b moves by z tan χ, so equal steps in tan χ are equal steps of b on the disk (equal steps
#: in χ erred by 22 % of the peak at χ = 82°, (6, 4), tail probe; tests/test_fmu_wake.py)
WAKE_SKEW_NODES = 24
WAKE_SKEW_MAX_DEG = 85.0
WAKE_SKEW_DEG = np.degrees(np.arctan(np.linspace(0.0, math.tan(math.radians(WAKE_SKEW_MAX_DEG)), WAKE_SKEW_NODES)))
#: tan χ step of the skew nodes
WAKE_DTAN = math.tan(math.radians(WAKE_SKEW_MAX_DEG)) / (WAKE_SKEW_NODES - 1)
#: azimuth nodes of the b/c tables: every 10° (periodic)
WAKE_AZIMUTHS = 36


def wake_probe_points(spec) -> np.ndarray:
    """(N_W, 3) hub-frame positions [R] of the probes below the disk, in the spec's order."""
    pts = [[p.x, p.y, p.z] for p in spec.probes if p.z > 0]
    return np.array(pts, dtype=float).reshape(-1, 3) / spec.radius_m


def wake_levels(spec) -> int:
    """Samples held: enough for the longest delay plus the two of the linear interpolation."""
    return int(math.ceil(spec.wake_history_s / spec.wake_sample_s - 1e-9)) + 2


def stream_foot(points: np.ndarray, chi: float, beta_h: float) -> tuple[np.ndarray, np.ndarray]:
    """b and c (THEORY 5.1) of hub points a at skew χ and hub wind azimuth β_h [rad]."""
    s = points[:, 2] / math.cos(chi)
    e = np.array([math.sin(chi) * math.cos(beta_h), math.sin(chi) * math.sin(beta_h), -math.cos(chi)])
    b = points + s[:, None] * e
    b[:, 2] = 0.0
    return b, b * np.array([-1.0, -1.0, 1.0])


def wake_tables(model: FiniteStateModel, points: np.ndarray) -> dict[str, np.ndarray]:
    """T_WAKE_BC (N_W, n_χ, n_β, 2, 3, n_states): blended (u, v, w) rows at b and c; T_WAKE_D (4 N_W, n_states):
    stacked rows at d; T_WD_X/Y/ETA: d's position for its run-time blend."""
    n_w = points.shape[0]
    n_states = model.cos.size + model.sin.size
    chis = np.radians(WAKE_SKEW_DEG)
    betas = np.arange(WAKE_AZIMUTHS) * (2.0 * math.pi / WAKE_AZIMUTHS)
    feet, node_chi, node_beta = [], [], []
    for chi in chis:
        for beta in betas:
            feet += list(stream_foot(points, float(chi), float(beta)))  # b then c
            node_chi += [chi] * (2 * n_w)
            node_beta += [beta] * (2 * n_w)
    allpts = np.vstack(feet)  # one FieldMap for every foot: the in-plane integrals are vectorised over points
    fmap = FieldMap(model, allpts, downstream=False)
    n = allpts.shape[0]
    st = fmap._stacked
    nb, x, y = np.array(node_beta), allpts[:, 0], allpts[:, 1]
    xw, yw = x * np.cos(nb) + y * np.sin(nb), -x * np.sin(nb) + y * np.cos(nb)  # wind frame, x upstream
    wgt = np.zeros(n)
    for chi in chis:
        sel = np.array(node_chi) == chi
        wgt[sel] = fmap.md_weight_at(xw, yw, float(chi))[sel]  # THEORY 4.5 at the node's own skew
    lam = (1.0 - wgt)[:, None] * st[:n] + wgt[:, None] * st[n : 2 * n]
    rows = np.stack([st[2 * n : 3 * n], st[3 * n :], lam], axis=1)  # (n, 3, n_states)
    # order of the points: χ, β, term (b, c), probe → (N_W, n_χ, n_β, 2, 3, n_states)
    # every row acts on M_NH-products (M_NH α of the history, M_NH Λ of the adjoint loads): the run time never forms
    # α = M_NH⁻¹(M_NH α), whose rounding cond(M_NH) ≈ 4e6 amplifies (FiniteStateModel.alpha_from_nh)
    rows = rows @ model.alpha_from_nh()
    out = rows.reshape(chis.size, betas.size, 2, n_w, 3, n_states).transpose(3, 0, 1, 2, 4, 5)
    d = -points
    dmap = FieldMap(model, d, downstream=False)
    return {
        "T_WAKE_BC": np.ascontiguousarray(out).ravel(), "T_WAKE_D": (dmap._stacked @ model.alpha_from_nh()).ravel(),
        "T_WD_X": d[:, 0],
        "T_WD_Y": d[:, 1], "T_WD_ETA": dmap.eta, "T_WAKE_Z": points[:, 2],
    }  # fmt: skip
