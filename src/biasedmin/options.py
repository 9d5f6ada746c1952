"""Option objects of the api: the fault model of discrete runs, the rarely used knobs of ``simulate``, and the
defaults that ``simulate`` and ``Consensus`` share.

Grouping them keeps every public function under a dozen parameters and validates each group once, where it
is built: ``bm.iterate(g, d, faults=bm.Faults(max_delay=2, loss=0.1))``,
``bm.simulate(grid, goals, options=bm.SimulateOptions(switch_substeps=4))``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._validation import positive
from .errors import ParameterError

__all__ = ["Faults", "SimulateOptions", "RTOL", "ATOL", "SETTLE_TOL", "DELAYS", "refuse_moved"]

#: Default relative / absolute tolerance of the adaptive (DP45) integration of ``simulate`` and of
#: ``Consensus(mode="continuous")``: at these the trajectory is within about 1e-6 of a tight solve_ivp
#: reference and of the exact chain solution (tests/test_simulate.py).
RTOL = 1e-9
ATOL = 1e-11
#: A simulation counts as settled when its final error against the exact equilibrium, max |x_i - d_i|, is at most
#: this times the smallest weight.
SETTLE_TOL = 1e-3

DELAYS = ("uniform", "fixed")


def _int_param(value: Any, name: str, low: int) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < low:
        raise ParameterError(f"{name} must be an integer >= {low}, got {value!r}")
    if value > 2**31 - 1:  # the kernels count rounds in machine integers
        raise ParameterError(f"{name} must be an integer <= {2**31 - 1}, got {value!r}")
    return int(value)


def _prob(value: Any, name: str, *, closed: bool) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    ok = 0.0 <= v <= 1.0 if closed else 0.0 <= v < 1.0
    if not (math.isfinite(v) and ok):
        raise ParameterError(f"{name} must lie in [0, 1{']' if closed else ')'}, got {value!r}")
    return v


@dataclass(frozen=True)
class Faults:
    """Imperfect links of discrete BMC rounds (``bm.iterate``, ``bm.Consensus``), validated when built.

    Parameters
    ----------
    max_gap : int
        Bounded activation gap ``B >= 1``: each follower is active in a round with probability ``p_active``
        and surely when it was idle for the last ``B - 1`` rounds (``B = 1``: synchronous).
    max_delay : int
        ``tau_max >= 0``: the value read on link ``i <- j`` in round ``k`` is ``x_j(k - tau)``,
        ``0 <= tau <= tau_max`` drawn per link and round (``delay="uniform"``) or always ``tau_max``
        (``delay="fixed"``, the worst case for chains).
    delay : {"uniform", "fixed"}
    loss : float
        Probability in ``[0, 1)`` that a message is lost; the receiver keeps the last value it received.
    noise : float
        ``delta >= 0``: every received value gets ``U(-delta, delta)`` added (needs ``delta < w_min``).
    p_active : float
        Activation probability of a follower in a round when ``max_gap > 1``.

    The default, ``Faults()``, is exact links (synchronous rounds); :attr:`any` says whether a fault is set.

    Examples
    --------
    >>> import biasedmin as bm
    >>> f = bm.Faults(max_delay=2, loss=0.1)
    >>> f.any, f.max_gap
    (True, 1)
    >>> bm.Faults().any
    False
    """

    max_gap: int = 1
    max_delay: int = 0
    delay: str = "uniform"
    loss: float = 0.0
    noise: float = 0.0
    p_active: float = 0.5

    def __post_init__(self) -> None:
        if self.delay not in DELAYS:
            raise ParameterError(f"delay must be one of {DELAYS}, got {self.delay!r}")
        set_ = object.__setattr__  # frozen: store the canonical (int / float) values once
        set_(self, "max_gap", _int_param(self.max_gap, "max_gap", 1))
        set_(self, "max_delay", _int_param(self.max_delay, "max_delay", 0))
        set_(self, "loss", _prob(self.loss, "loss", closed=False))
        set_(self, "noise", positive(self.noise, "noise", allow_zero=True))
        set_(self, "p_active", _prob(self.p_active, "p_active", closed=True))

    @property
    def any(self) -> bool:
        """Whether these links differ from exact synchronous ones (``Faults()``)."""
        return self != Faults()

    @property
    def comm(self) -> bool:
        """Whether a fault that changes what is received or when is on (gap, delay, loss, noise)."""
        return self.max_gap > 1 or self.max_delay > 0 or self.loss > 0 or self.noise > 0


@dataclass(frozen=True)
class SimulateOptions:
    """The rarely changed knobs of :func:`biasedmin.simulate`, validated when built.

    Parameters
    ----------
    rtol, atol : float
        Tolerances of ``integrator="dp45"`` (defaults :data:`RTOL`, :data:`ATOL`, shared with
        ``Consensus(mode="continuous")``).
    switch_substeps : int
        Grids with ``"dp45"`` only. 0 (default): off. k >= 2: the cells whose parent switched within a step
        are re-integrated with k RK4 substeps (see :func:`biasedmin.simulate`).
    tol : float
        The run counts as settled when its final error against the exact equilibrium, ``max_i |x_i - d_i|``,
        is at most ``tol`` times the smallest weight
        (default :data:`SETTLE_TOL`).
    x0_scale : float, optional
        Scale of ``x0="random"`` / ``"high"``; default the largest equilibrium distance.
    progress : bool
        Show a progress bar (rich) over the sample times.

    Examples
    --------
    >>> import biasedmin as bm
    >>> bm.SimulateOptions(switch_substeps=4).switch_substeps
    4
    """

    rtol: float = RTOL
    atol: float = ATOL
    switch_substeps: int = 0
    tol: float = SETTLE_TOL
    x0_scale: float | None = None
    progress: bool = False

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "rtol", positive(self.rtol, "rtol"))
        set_(self, "atol", positive(self.atol, "atol"))
        set_(self, "tol", positive(self.tol, "tol"))
        if self.x0_scale is not None:
            set_(self, "x0_scale", positive(self.x0_scale, "x0_scale"))
        sub = self.switch_substeps
        if not isinstance(sub, (int, np.integer)) or isinstance(sub, bool) or not (sub == 0 or 2 <= sub <= 64):
            # >= 2: the re-integration checks itself against half as many substeps
            raise ParameterError(f"switch_substeps must be 0 (off) or an integer from 2 to 64, got {sub!r}")


def refuse_moved(func: str, given: dict, moved: dict[str, str]) -> None:
    """Refuse keywords that moved into an option object (naming where they went), and unknown ones as Python
    does (TypeError)."""
    for key in given:
        if key in moved:
            raise ParameterError(f"{func}(): {key}= moved: pass {moved[key]}")
    if given:
        raise TypeError(f"{func}() got an unexpected keyword argument {next(iter(given))!r}")
