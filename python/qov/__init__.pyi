"""Type stubs of the qov Python package."""

import os
from typing import Dict, Iterator, List, Mapping, NamedTuple, Optional, Sequence, Tuple, Union

import numpy as np
import pandas as pd

from ._types import Diagnostic as Diagnostic
from ._types import Equation as Equation
from ._types import Equations as Equations
from ._types import Parameter as Parameter
from ._types import Simulation as Simulation
from ._types import StateSpace as StateSpace

__version__: str

class Error(Exception):
    """A qov call was refused: an unknown name, a value out of range, a spec that does not parse."""

class ModelError(Error):
    """Model text with errors; the message is the file:line:col diagnostics the CLI prints."""

    diagnostics: List[Diagnostic]

class Road:
    kind: str
    settings: Dict[str, object]
    def __init__(self, kind: str = "bump", **settings: object) -> None: ...

class Controller:
    kind: str
    settings: Dict[str, object]
    def __init__(self, kind: str = "passive", **settings: object) -> None: ...

SpecLike = Union[str, Road, Controller, None]
VarySpec = Union[Mapping[str, Union[str, Tuple[float, float], Tuple[float, float, int]]], Sequence[str]]

def builtins() -> List[str]: ...

class Model:
    @classmethod
    def builtin(cls, name: str) -> Model: ...
    @classmethod
    def from_file(cls, path: Union[str, os.PathLike[str]]) -> Model: ...
    @classmethod
    def from_text(cls, text: str, name: str = "<text>.qov") -> Model: ...
    @property
    def name(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def parameters(self) -> Dict[str, Parameter]: ...
    @property
    def signals(self) -> Dict[str, List[str]]: ...
    def __getitem__(self, name: str) -> float: ...
    def set(self, values: Optional[Mapping[str, float]] = None, **kwargs: float) -> Model: ...
    def equations(self) -> Equations: ...
    def _repr_latex_(self) -> str: ...
    def ss(self) -> StateSpace: ...
    def to_control(self): ...
    def export(self, to: str) -> str: ...
    def modes(self) -> pd.DataFrame: ...
    def poles(self) -> np.ndarray: ...
    def freq(
        self,
        f: Union[Sequence[float], np.ndarray],
        input: Optional[str] = None,
        controller: SpecLike = None,
        amplitude: float = 0.015,
    ) -> pd.DataFrame: ...
    def simulate(
        self,
        road: SpecLike = "bump",
        controller: SpecLike = "passive",
        duration: float = 5.0,
        dt: float = 1e-4,
        integrator: str = "rk4",
        every: int = 1,
    ) -> Simulation: ...
    def random_road_rms(
        self, road_class: str = "C", speed: float = 20.0, coherence: Optional[float] = None
    ) -> Dict[str, float]: ...

def shard_runs(total: int, shard: Tuple[int, int]) -> range: ...
def sweep(
    model: Model,
    vary: VarySpec,
    metrics: Optional[Sequence[str]] = None,
    road: SpecLike = "bump",
    controller: SpecLike = "passive",
    duration: float = 5.0,
    dt: float = 1e-4,
    integrator: str = "rk4",
    samples: Optional[int] = None,
    seed: Optional[int] = None,
    kernel: str = "auto",
    precision: str = "f64",
    shard: Tuple[int, int] = (1, 1),
) -> pd.DataFrame: ...
def sweep_chunks(
    model: Model,
    vary: VarySpec,
    chunk_size: int = 4096,
    shard: Tuple[int, int] = (1, 1),
    **kwargs: object,
) -> Iterator[pd.DataFrame]: ...
