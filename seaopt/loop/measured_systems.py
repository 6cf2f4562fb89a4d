"""The python-control route on a measured plant: the block diagram's controller closed around the data.

The independent check of :mod:`seaopt.loop.measured` for the maps that see the plant. The
controller (feedforward + PD + DOB, the blocks of :mod:`seaopt.loop.systems`) is interconnected by
python-control and evaluated at each frequency: ``u = K_r r - K_y y_m - K_yd ydot_m``. The plant is
a python-control ``FrequencyResponseData`` with python-control's own interpolation (a cubic
spline of the real and imaginary parts, ``smooth=True``) through the measured points; beyond the
band, the model's response (the actuator and load blocks) times the measured/model ratio at the
band's end, the same extension the exact check makes. The loop is then closed point by point,
``tau = P (u + d)``, ``y_m = tau + n``, ``ydot_m = j w tau + n_dot``.

``H_qly``, the nominal loop and everything that needs poles or state space stay on the model
(:mod:`seaopt.loop.systems`): the data do not reach them.
"""

from __future__ import annotations

from collections.abc import Callable

import control as ct
import numpy as np

from .controller import Design
from .diagram import Diagrams
from .model import Load
from .responses import LoopSpec
from .statespace import channel_response
from .systems import actuator_block, dob_block, load_block, loop_gain_system, map_response_function, pd_block

__all__ = ["plant_frd", "controller_response", "map_function", "loop_gain", "EXTENSION"]

#: the frequencies [rad/s] the plant's response is extended to beyond the band, and points per decade
EXTENSION = (1e-4, 1e8, 200)


def _model_plant(spec: LoopSpec, load: Load, omega: np.ndarray) -> np.ndarray:
    """The model's loaded plant with the loop delay, from the actuator and load blocks."""
    plant = ct.interconnect([actuator_block(spec.actuator), load_block(load)], inplist=["actuator.tau_m"],
                            inputs=["tau_m"], outlist=["actuator.tau", "actuator.tau_dot"],
                            outputs=["tau", "tau_dot"])
    return channel_response(plant, "tau", "tau_m", omega) * np.exp(-1j * omega * spec.delay)


def plant_frd(spec: LoopSpec, load: Load) -> ct.FrequencyResponseData:
    """The measured plant at ``load`` as an interpolating FRD over :data:`EXTENSION`."""
    assert spec.measured is not None
    data = spec.measured.measurement(load.I_l)
    lo, hi, per_decade = EXTENSION
    below = np.geomspace(lo, data.omega[0], max(int(np.log10(data.omega[0] / lo) * per_decade), 2))[:-1]
    above = np.geomspace(data.omega[-1], hi, max(int(np.log10(hi / data.omega[-1]) * per_decade), 2))[1:]
    # the model at the band's two ends and beyond it, in one evaluation of one interconnection
    model = _model_plant(spec, load, np.concatenate([data.omega[[0, -1]], below, above]))
    at_ends, model_below, model_above = model[:2], model[2:2 + below.size], model[2 + below.size:]
    edges = data.response[[0, -1]] / at_ends
    values = np.concatenate([model_below * edges[0], data.response, model_above * edges[1]])
    return ct.frd(values, np.concatenate([below, data.omega, above]), smooth=True)


def controller_response(spec: LoopSpec, design: Design, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(K_r, K_c)`` at ``omega``: ``u = K_r r - K_c y``, ``K_c = K_y + j w K_yd`` for a measured ``y``."""
    ctrl = ct.interconnect([pd_block(spec, design), dob_block(spec, design.wc),
                            ct.summing_junction(["u_c", "-dhat"], "u", name="u_sum")],
                           inplist=[["pd.r"], ["pd.y_m", "dob.y_m"], ["pd.ydot_m"]],
                           inputs=["r", "y_m", "ydot_m"], outlist=["u_sum.u"], outputs=["u"])
    w = np.asarray(omega, dtype=float)
    k_r = channel_response(ctrl, "u", "r", w)
    k_c = -(channel_response(ctrl, "u", "y_m", w) + 1j * w * channel_response(ctrl, "u", "ydot_m", w))
    return k_r, k_c


def _closed(name: str, p: np.ndarray, k_r: np.ndarray, k_c: np.ndarray) -> np.ndarray:
    den = 1.0 + p * k_c
    return {"H_ry": p * k_r / den, "H_dy": p / den, "H_ny": -p * k_c / den, "H_ru": k_r / den,
            "L": p * k_c, "S": 1.0 / den, "T": p * k_c / den, "H_nu": -k_c / den}[name]


def map_function(spec: LoopSpec, name: str, design: Design, load: Load | None = None,
                 diagrams: Diagrams | None = None, *,
                 modal: bool = False) -> Callable[[np.ndarray], np.ndarray]:
    """``omega -> H(j omega)`` through python-control: on the data where the map sees the plant.

    Without a measured plant, for the nominal loop and for ``H_qly`` this is
    :func:`seaopt.loop.systems.map_response_function` itself (``diagrams`` and ``modal`` as there;
    on the data ``modal`` changes nothing).
    """
    if spec.measured is None or load is None or name == "H_qly":
        return map_response_function(spec, name, design, load, diagrams, modal=modal)
    plant = plant_frd(spec, load)

    def response(omega: np.ndarray) -> np.ndarray:
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        p = np.asarray(plant.eval(w), dtype=complex).reshape(w.shape)
        return _closed(name, p, *controller_response(spec, design, w))

    return response


def loop_gain(spec: LoopSpec, design: Design, load: Load | None = None,
              diagrams: Diagrams | None = None) -> ct.LTI:
    """``L`` for :func:`control.stability_margins`: an FRD on the measured plant's points, else a system.

    ``diagrams``: where the model's open block diagrams are kept (:mod:`seaopt.loop.diagram`).
    """
    if spec.measured is None or load is None:
        return loop_gain_system(spec, design, load, diagrams)
    plant = plant_frd(spec, load)
    w = np.asarray(plant.omega, dtype=float)
    _, k_c = controller_response(spec, design, w)
    p = np.asarray(plant.frdata, dtype=complex).reshape(w.shape)
    return ct.frd(p * k_c, w, smooth=True)
