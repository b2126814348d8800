"""Small typed records the qov package returns."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, List, NamedTuple, Optional

import numpy as np


class Diagnostic(NamedTuple):
    """One error in a model text, at its place (line and column from 1)."""

    file: str
    line: int
    column: int
    message: str
    label: Optional[str]
    hint: Optional[str]
    rendered: str

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}: {self.message}"


class Parameter(NamedTuple):
    """A model parameter: its value in SI units, its unit as written in the model, what it is."""

    value: float
    unit: str
    description: str
    role: str


@dataclass(frozen=True)
class StateSpace:
    """The numeric state space dx/dt = A x + B u, y = C x + D u with every signal named.

    The inputs are the actuator forces, then the road displacements, then (when a damper ends on a
    road) the road velocities ``<road>_dot``. ``raw`` holds every matrix of ``qov ss --format json``
    (``A``, ``Bu``, ``Bw``, ``Bw_rate``, ``C``, ``Du``, ``Dw``, ``Dw_rate``, ...).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: List[str]
    inputs: List[str]
    outputs: List[str]
    name: str
    raw: Dict[str, object] = field(repr=False, compare=False)

    def __iter__(self):
        """``A, B, C, D = model.ss()``."""
        return iter((self.A, self.B, self.C, self.D))


class Equation(NamedTuple):
    """Newton's equation of one DOF, as text and as LaTeX."""

    dof: str
    text: str
    latex: str


class Equations(tuple):
    """Newton's equations of a model, one per DOF; Jupyter shows them as LaTeX."""

    def __new__(cls, equations, latex_document: str):
        self = super().__new__(cls, equations)
        self.latex_document = latex_document
        return self

    @property
    def text(self) -> str:
        """Every equation as text, one a line."""
        return "\n".join(e.text for e in self)

    @property
    def latex(self) -> str:
        """Every equation as LaTeX (an amsmath ``align`` body, one a line)."""
        return " \\\\\n".join(e.latex for e in self)

    def __str__(self) -> str:
        return self.text

    def _repr_latex_(self) -> str:
        rows = [e.latex.replace("=", "&=", 1) for e in self]
        return "$$\\begin{aligned}\n" + " \\\\\n".join(rows) + "\n\\end{aligned}$$"


@dataclass
class Simulation:
    """One simulation: the time series (``df``, time as the index, units in ``df.attrs['units']``), the
    metrics as nested dicts, and what ran (``info``: engine, road, law, seconds)."""

    df: "object"
    metrics: Dict[str, object]
    info: Dict[str, object]

    def __iter__(self):
        """``df, metrics = model.simulate(...)``."""
        return iter((self.df, self.metrics))
