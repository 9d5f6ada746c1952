"""The small interface every engine implements, and the result it returns."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np


@dataclass
class RelaxResult:
    """What an engine's equilibrium run returns (flat state layout)."""

    x: np.ndarray
    method: str
    rounds: int = 0
    converged: bool = True
    updates: int = 0
    residual: float = 0.0
    info: dict[str, Any] = field(default_factory=dict)


@dataclass
class IntegrateResult:
    """What an engine's ODE integration returns: states at the requested scaled times s = t / eps."""

    states: list[np.ndarray]
    e_max: np.ndarray
    e_min: np.ndarray
    steps: int
    rejected: int
    info: dict = field(default_factory=dict)


class Engine(Protocol):
    """Interchangeable implementation of the BMC operations (see DESIGN.md, engines)."""

    name: str

    def equilibrium(self, model: Any, leaders: np.ndarray, method: str, *, x0: np.ndarray | None, tol: float,
                    max_rounds: int, seed: int, **options: Any) -> RelaxResult: ...

    def integrate(self, model: Any, leaders: np.ndarray, *, x0: np.ndarray, s_samples: np.ndarray,
                  rtol: float, atol: float, integrator: str, ds: float | None,
                  progress: bool, **options: Any) -> IntegrateResult: ...
