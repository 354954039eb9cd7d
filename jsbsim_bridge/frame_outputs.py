"""What a run records of each frame: the ``frames.csv`` row, the flight's excursions and final state for
``summary.json``, and the FlightGear packet.

:class:`FrameRecorder` writes the CSV (header, one row per frame, flushed every :data:`CSV_FLUSH_S` of simulated
time) and keeps, from the same values it writes, the maxima of |φ|, |θ|, |ψ − ψ(0)| (wrapped to ±180°) and
|h − h(0)| and the last CAS and altitude: the summary's ``excursions`` and ``final`` are those of the CSV's rows.
"""

from __future__ import annotations

import csv
import math

from .coupling import PROBES
from .pilot import wrap_deg
from .units import FT_M, LBFFT_NM

CSV_FLUSH_S = 1.0

STATE_COLUMNS = {
    "h_ft": "position/h-sl-ft", "u_fps": "velocities/u-fps", "v_fps": "velocities/v-fps", "w_fps": "velocities/w-fps",
    "vdown_fps": "velocities/v-down-fps", "vc_kt": "velocities/vc-kts", "theta_deg": "attitude/theta-deg",
    "phi_deg": "attitude/phi-deg", "psi_deg": "attitude/psi-deg", "p_rps": "velocities/p-rad_sec",
    "q_rps": "velocities/q-rad_sec", "r_rps": "velocities/r-rad_sec", "rotor_rpm": "propulsion/engine/rotor-rpm",
    "thrust_lbs": "propulsion/engine/thrust-lbs", "fg_nu": "propulsion/engine/induced-inflow-ratio",
    "fg_vi_fps": "propulsion/engine/vi-fps", "fg_theta_dw_rad": "propulsion/engine/theta-downwash-rad",
    "bridge_theta_dw_rad": "bridge/theta-downwash-rad", "bridge_vi_fps": "bridge/vi-fps",
    "moment_m_aero_lbsft": "moments/m-aero-lbsft", "torque_lbsft": "propulsion/engine/torque-lbsft",
}  # fmt: skip
#: the FMU's scalar outputs in the CSV (NaN without an FMU); ``wake_skew`` is written as ``wake_skew_rad``
FMU_COLUMNS = ("lambda_0", "lambda_1c", "lambda_1s", "mean_inflow", "wake_skew")
#: the hub's height above the terrain (``ground.GroundFeed``: the rotor FMU's ``ground_height`` input), the main
#: rotor's shaft power Q Ω (``MainRotor.main_rotor_power_ftlbf_s``) and thrust (``MainRotor.main_rotor_thrust_lbf``);
#: NaN where the recorder is not given them
GROUND_COLUMNS = ("ground_height_m", "main_power_kw", "main_thrust_lbf")
#: [kW per ft·lbf/s]
FTLBF_S_KW = LBFFT_NM / 1000.0


def csv_header(commands) -> list[str]:
    """The columns of frames.csv, given the pilot's command names (``controls.PILOT_COMMANDS``)."""
    return ["t_s", *STATE_COLUMNS, *(f"cmd_{c}" for c in commands), "lambda_0", "lambda_1c", "lambda_1s",
            "mean_inflow", "wake_skew_rad", *(f"{p}_{c}_ms" for p in PROBES for c in "uvw"), *GROUND_COLUMNS,
            "inflow_step_us", "frame_us"]  # fmt: skip


class Excursions:
    """The maxima of |φ|, |θ|, the heading change and the altitude change over the frames seen, and the last CAS
    and altitude; ``reference`` is the state at t = 0 (the trim point) the changes are taken from."""

    def __init__(self, heading0_deg: float, altitude0_ft: float) -> None:
        self.heading0_deg, self.altitude0_ft = heading0_deg, altitude0_ft
        self.phi_deg = self.theta_deg = self.heading_deg = self.altitude_ft = 0.0
        self.final: tuple[float, float] | None = None  # (CAS [kt], altitude [ft]) of the last frame

    def add(self, phi_deg: float, theta_deg: float, psi_deg: float, h_ft: float, cas_kt: float) -> None:
        self.phi_deg = max(self.phi_deg, abs(phi_deg))
        self.theta_deg = max(self.theta_deg, abs(theta_deg))
        self.heading_deg = max(self.heading_deg, abs(wrap_deg(psi_deg - self.heading0_deg)))
        self.altitude_ft = max(self.altitude_ft, abs(h_ft - self.altitude0_ft))
        self.final = (cas_kt, h_ft)

    def report(self) -> dict:
        """summary.json's ``excursions`` and ``final`` (both None when no frame was recorded)."""
        if self.final is None:
            return {"excursions": None, "final": None}
        return {"excursions": {"phi_deg": self.phi_deg, "theta_deg": self.theta_deg,
                               "heading_change_deg": self.heading_deg, "altitude_change_ft": self.altitude_ft},
                "final": {"cas_kt": self.final[0], "altitude_ft": self.final[1]}}  # fmt: skip


class FrameRecorder:
    """frames.csv of one run, streamed: :meth:`row` writes a frame, flushing once a simulated second.  ``ground``:
    a ``ground.GroundFeed`` for ``ground_height_m``; ``power``, ``thrust``: callables of the main rotor's power
    [ft·lbf/s] and thrust [lbf] for ``main_power_kw``, ``main_thrust_lbf`` (each None: NaN)."""

    def __init__(self, fh, fdm, commands: dict[str, str], ground=None, power=None, thrust=None) -> None:
        pm = fdm.get_property_manager()
        self.fh = fh
        self.ground, self.power, self.thrust = ground, power, thrust
        self.writer = csv.writer(fh)
        self.writer.writerow(csv_header(commands))
        self.nodes = [pm.get_node(p, False) for p in STATE_COLUMNS.values()]
        self.cmd_nodes = [pm.get_node(p, False) for p in commands.values()]
        names = list(STATE_COLUMNS)
        # positions in the row (t_s first) of the values the excursions take
        self._ix = tuple(1 + names.index(k) for k in ("phi_deg", "theta_deg", "psi_deg", "h_ft", "vc_kt"))
        self.excursions = Excursions(fdm["attitude/psi-deg"], fdm["position/h-sl-ft"])
        self._last_flush = 0.0

    def row(self, t: float, dt: float, out: dict, inflow_us: float, frame_us: float) -> None:
        """The row of the frame [t, t + dt]: the state at t + dt, the commands, the FMU's outputs, the timings."""
        row = [t + dt, *(n.get_double_value() for n in self.nodes), *(n.get_double_value() for n in self.cmd_nodes)]
        row += [out.get(x, math.nan) for x in FMU_COLUMNS]
        row += [float(v) for p in PROBES for v in (out[p] if p in out else (math.nan,) * 3)]
        row += [self.ground.hub_height_m() if self.ground is not None else math.nan,
                self.power() * FTLBF_S_KW if self.power is not None else math.nan,
                self.thrust() if self.thrust is not None else math.nan, inflow_us, frame_us]  # fmt: skip
        self.writer.writerow(row)
        i = self._ix
        self.excursions.add(row[i[0]], row[i[1]], row[i[2]], row[i[3]], row[i[4]])
        if t - self._last_flush >= CSV_FLUSH_S:
            self.fh.flush()
            self._last_flush = t

    def value(self, column: str) -> float:
        """The current value of a state column (the progress bar's CAS and height)."""
        return self.nodes[list(STATE_COLUMNS).index(column)].get_double_value()


def fdm_packet(fdm) -> dict:
    """The aircraft's state for FlightGear's native-FDM packet (SI, radians)."""
    return {
        "lon_rad": fdm["position/long-gc-rad"], "lat_rad": fdm["position/lat-gc-rad"],
        "alt_m": fdm["position/h-sl-ft"] * FT_M, "agl_m": fdm["position/h-agl-ft"] * FT_M,
        "phi_rad": fdm["attitude/phi-rad"], "theta_rad": fdm["attitude/theta-rad"], "psi_rad": fdm["attitude/psi-rad"],
        "alpha_rad": fdm["aero/alpha-rad"], "beta_rad": fdm["aero/beta-rad"],
        "v_north_mps": fdm["velocities/v-north-fps"] * FT_M, "v_east_mps": fdm["velocities/v-east-fps"] * FT_M,
        "v_down_mps": fdm["velocities/v-down-fps"] * FT_M, "vcas_mps": fdm["velocities/vc-fps"] * FT_M,
        "num_engines": 1, "rpm": [fdm["propulsion/engine/rotor-rpm"]],
    }  # fmt: skip
