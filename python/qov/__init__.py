"""qov from Python: lumped mass-spring-damper vehicle and seated-human vibration models.

Every call is one call of the qov Rust library; simulations, frequency responses and sweeps run with the
GIL released. Results are numpy arrays and pandas DataFrames::

    import qov
    model = qov.Model.builtin("quarter-7dof").set(ksp=25e3)
    A, B, C, D = model.ss()
    run = model.simulate(road="bump", controller="skyhook:csky=2500", duration=3.0)
    run.df["zsp"].max(), run.metrics["metrics"]["zsp"]["rms"]
"""

from __future__ import annotations

import json
import math
import os
from typing import Dict, Iterable, Iterator, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native
from ._native import Error, ModelError
from ._types import Diagnostic, Equation, Equations, Parameter, Simulation, StateSpace

__all__ = [
    "Controller",
    "Diagnostic",
    "Equation",
    "Equations",
    "Error",
    "Model",
    "ModelError",
    "Parameter",
    "Road",
    "Simulation",
    "StateSpace",
    "builtins",
    "shard_runs",
    "sweep",
    "sweep_chunks",
]

__version__ = _native.__version__


def _spec(kind: str, settings: Mapping[str, object]) -> str:
    parts = []
    for key, value in settings.items():
        if value is True:
            parts.append(key)
        elif value is False or value is None:
            continue
        else:
            parts.append(f"{key}={value!r}" if isinstance(value, float) else f"{key}={value}")
    return kind + (":" + ",".join(parts) if parts else "")


class Road:
    """A road, as the command line's ``--road`` spec: ``Road("bump", height=0.05)`` is
    ``"bump:height=0.05"``. Kinds: bump, step, sine, chirp, iso8608, csv, flat."""

    def __init__(self, kind: str = "bump", **settings: object) -> None:
        self.kind = kind
        self.settings = dict(settings)

    def __str__(self) -> str:
        return _spec(self.kind, self.settings)

    def __repr__(self) -> str:
        return f"qov.Road({str(self)!r})"


class Controller:
    """A controller, as the command line's spec: ``Controller("skyhook", csky=2500, semi_active=True)``
    is ``"skyhook:csky=2500,semi_active"``. Kinds: passive, skyhook, groundhook, hybrid."""

    def __init__(self, kind: str = "passive", **settings: object) -> None:
        self.kind = kind
        self.settings = dict(settings)

    def __str__(self) -> str:
        return _spec(self.kind, self.settings)

    def __repr__(self) -> str:
        return f"qov.Controller({str(self)!r})"


SpecLike = Union[str, Road, Controller, None]


def builtins() -> List[str]:
    """The names of the built-in models."""
    return list(_native.Plant.builtins())


def _pandas():
    import pandas as pd

    return pd


class Model:
    """A validated model with a value for every parameter (the Rust library's ``qov::Plant``).

    Make one with :meth:`builtin`, :meth:`from_file` or :meth:`from_text`; :meth:`set` returns a new
    model with parameters changed. Models pickle (by their text and parameter values), so they can be
    sent to other processes, e.g. Dask workers.
    """

    __slots__ = ("_plant", "_origin", "_set")

    def __init__(self, plant: "_native.Plant", origin: Tuple[str, ...], changed: Tuple[Tuple[str, float], ...] = ()):
        self._plant = plant
        self._origin = origin
        self._set = changed

    # ---- making one ---------------------------------------------------------------------------------
    @classmethod
    def builtin(cls, name: str) -> "Model":
        """The built-in model ``name`` (``qov.builtins()`` lists them), e.g. ``"quarter-7dof"``."""
        return cls(_native.Plant.builtin(name), ("builtin", name))

    @classmethod
    def from_file(cls, path: Union[str, "os.PathLike[str]"]) -> "Model":
        """The model in the ``.qov`` file at ``path``; errors in it raise :class:`ModelError`."""
        path = os.fspath(path)
        plant = _native.Plant.from_file(path)
        with open(path, encoding="utf-8") as f:
            text = f.read()
        return cls(plant, ("text", path, text))

    @classmethod
    def from_text(cls, text: str, name: str = "<text>.qov") -> "Model":
        """The model in ``text``; ``name`` is the file name the diagnostics show."""
        return cls(_native.Plant.from_text(name, text), ("text", name, text))

    def __reduce__(self):
        return (_rebuild, (self._origin, self._set))

    # ---- what it is ---------------------------------------------------------------------------------
    @property
    def name(self) -> str:
        """The model's name (its ``model`` line)."""
        return self._plant.name()

    @property
    def source(self) -> str:
        """Where the model came from."""
        return self._plant.source()

    @property
    def parameters(self) -> Dict[str, Parameter]:
        """Every parameter, in declaration order: name -> ``Parameter(value, unit, description, role)``."""
        return {n: Parameter(v, u, d, r) for n, v, u, d, r in self._plant.parameters()}

    def __getitem__(self, name: str) -> float:
        """The value of parameter ``name``."""
        try:
            return self.parameters[name].value
        except KeyError:
            raise Error(f"unknown parameter `{name}`; the model has {', '.join(self.parameters)}") from None

    def set(self, values: Optional[Mapping[str, float]] = None, **kwargs: float) -> "Model":
        """A new model with the given parameters changed (SI units): ``model.set(ksp=25e3)``."""
        changed = dict(values or {})
        changed.update(kwargs)
        pairs = tuple((str(k), float(v)) for k, v in changed.items())
        return Model(self._plant.set(list(pairs)), self._origin, self._set + pairs)

    @property
    def signals(self) -> Dict[str, List[str]]:
        """The names of the DOFs, states, roads, actuators and outputs."""
        return dict(self._plant.signals())

    def __repr__(self) -> str:
        changed = "".join(f", {k}={v!r}" for k, v in self._set)
        return f"<qov.Model {self.name!r} from {self.source}{changed}>"

    # ---- equations and the state space --------------------------------------------------------------
    def equations(self) -> Equations:
        """Newton's equations, one per DOF, as text and LaTeX (Jupyter shows them typeset)."""
        eqs = [Equation(*e) for e in self._plant.equations()]
        return Equations(eqs, self._plant.export("latex"))

    def _repr_latex_(self) -> str:
        return self.equations()._repr_latex_()

    def ss(self) -> StateSpace:
        """The numeric state space at the model's parameter values (the numbers of ``qov ss --format
        json``, bit for bit), with the state, input and output names."""
        raw = json.loads(self._plant.ss_json())

        def m(key: str, rows: int) -> np.ndarray:
            a = np.array(raw[key], dtype=float)
            return a.reshape(rows, -1) if a.size == 0 or a.ndim != 2 else a

        n, p = len(raw["states"]), len(raw["outputs"])
        b_parts = [m("Bu", n), m("Bw", n)]
        d_parts = [m("Du", p), m("Dw", p)]
        inputs = list(raw["controls"]) + list(raw["roads"])
        if self._plant.uses_road_rate():
            b_parts.append(m("Bw_rate", n))
            d_parts.append(m("Dw_rate", p))
            inputs += [f"{r}_dot" for r in raw["roads"]]
        return StateSpace(
            A=m("A", n),
            B=np.hstack(b_parts),
            C=m("C", p),
            D=np.hstack(d_parts),
            states=list(raw["states"]),
            inputs=inputs,
            outputs=list(raw["outputs"]),
            name=raw["model"],
            raw=raw,
        )

    def to_control(self):
        """The state space as a python-control ``StateSpace`` with every signal named (needs
        ``pip install control``)."""
        try:
            import control
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("Model.to_control() needs python-control: pip install control") from e
        s = self.ss()
        return control.ss(s.A, s.B, s.C, s.D, states=s.states, inputs=s.inputs, outputs=s.outputs, name=s.name)

    def export(self, to: str) -> str:
        """The model for another tool, as ``qov export --to``: octave, python, modelica, json or latex."""
        return self._plant.export(to)

    # ---- analysis ----------------------------------------------------------------------------------
    def modes(self):
        """The modes, slowest first: a DataFrame with the natural and damped frequencies (Hz), damping
        ratios, eigenvalues, the dominant DOF and, per DOF, the mode shape (complex)."""
        pd = _pandas()
        rows = self._plant.modes()
        dofs = self._plant.mode_dofs()
        records = []
        for r in rows:
            rec = {k: r[k] for k in ("kind", "frequency_hz", "damped_frequency_hz", "damping_ratio", "time_constant_s", "dominant")}
            rec["eigenvalue"] = complex(r["eigenvalue_re"], r["eigenvalue_im"])
            for dof, (re, im) in zip(dofs, r["shape"]):
                rec[f"shape_{dof}"] = complex(re, im)
            records.append(rec)
        df = pd.DataFrame.from_records(records)
        df.index.name = "mode"
        df.attrs["units"] = {"frequency_hz": "Hz", "damped_frequency_hz": "Hz", "damping_ratio": "1", "time_constant_s": "s"}
        return df

    def poles(self) -> np.ndarray:
        """Every eigenvalue of A, from the modal analysis: each oscillating mode's pair, then the
        overdamped ones."""
        out = []
        for r in self._plant.modes():
            z = complex(r["eigenvalue_re"], r["eigenvalue_im"])
            out.append(z)
            if r["kind"] == "oscillating":
                out.append(z.conjugate())
        return np.array(out)

    def freq(
        self,
        f: Union[Sequence[float], np.ndarray],
        input: Optional[str] = None,
        controller: SpecLike = None,
        amplitude: float = 0.015,
    ):
        """The frequency response at the frequencies ``f`` (Hz), frequency as the index, one column per
        output, units (per unit input) in ``df.attrs['units']``.

        Without ``controller``: the exact linear response of every output to ``input`` (a road or an
        actuator; default the first road), complex; ``np.abs(df)`` is the transmissibility ``qov freq``
        prints. With ``controller`` (e.g. ``"skyhook:csky=2500"``): the controller-in-the-loop sine
        sweep of ``qov freq --controller``, every road channel driven by ``amplitude`` sin(w t) until
        periodic; the DataFrame holds each output's amplitude ratio (half its peak-to-peak over
        ``amplitude``) and ``df.attrs['first_harmonic']`` the complex first harmonics. The GIL is
        released while it runs."""
        pd = _pandas()
        freqs = [float(x) for x in np.atleast_1d(np.asarray(f, dtype=float))]
        sig = self.signals
        if controller is not None:
            if input is not None and input not in sig["roads"]:
                raise Error("the sine sweep drives the roads: give no input= with controller=")
            outputs, ratio, re, im = self._plant.sine_sweep(str(controller), freqs, float(amplitude))
            k, n = len(freqs), len(outputs)
            index = pd.Index(freqs, name="frequency_hz")
            df = pd.DataFrame(np.frombuffer(ratio, dtype=np.float64).reshape(n, k).T, index=index, columns=list(outputs))
            harmonic = np.frombuffer(re, dtype=np.float64).reshape(n, k) + 1j * np.frombuffer(im, dtype=np.float64).reshape(n, k)
            df.attrs["first_harmonic"] = pd.DataFrame(harmonic.T, index=index, columns=list(outputs))
            df.attrs["units"] = {o: f"{u}/m" if u else "" for o, u in zip(outputs, self._plant.units(list(outputs)))}
            df.attrs["method"] = "sine sweep"
            df.attrs["controller"] = str(controller)
            return df
        if input is None:
            if not sig["roads"]:
                raise Error(f"model `{self.name}` has no road: give input= an actuator ({', '.join(sig['actuators'])})")
            input = sig["roads"][0]
        outputs, re, im = self._plant.freq(input, freqs)
        k = len(freqs)
        values = np.frombuffer(re, dtype=np.float64).reshape(len(outputs), k) + 1j * np.frombuffer(im, dtype=np.float64).reshape(len(outputs), k)
        df = pd.DataFrame(values.T, index=pd.Index(freqs, name="frequency_hz"), columns=list(outputs))
        per = "m" if input in sig["roads"] else "N"
        df.attrs["units"] = {o: f"{u}/{per}" if u else "" for o, u in zip(outputs, self._plant.units(list(outputs)))}
        df.attrs["input"] = input
        return df

    def simulate(
        self,
        road: SpecLike = "bump",
        controller: SpecLike = "passive",
        duration: float = 5.0,
        dt: float = 1e-4,
        integrator: str = "rk4",
        every: int = 1,
    ) -> Simulation:
        """Simulates the model over ``road`` with ``controller`` on its actuators (spec strings as on the
        command line, e.g. ``"bump:height=0.05"``, ``"skyhook:csky=2500,semi_active"``, or
        :class:`Road` / :class:`Controller`). Returns a :class:`Simulation`: ``df`` has the columns of
        ``qov sim --out``'s ``timeseries.csv`` (every ``every``-th step and the last), time as the index;
        ``metrics`` are the run's metrics. The GIL is released while it runs."""
        pd = _pandas()
        columns, data, metrics, info = self._plant.simulate(
            str(road if road is not None else "flat"),
            str(controller if controller is not None else "passive"),
            float(duration),
            float(dt),
            integrator,
            int(every),
        )
        values = np.frombuffer(data, dtype=np.float64).reshape(-1, len(columns))
        df = pd.DataFrame(values[:, 1:], index=pd.Index(values[:, 0], name="time"), columns=list(columns[1:]))
        units = dict(zip(columns, self._plant.units(list(columns))))
        units["time"] = "s"
        df.attrs["units"] = units
        df.attrs["model"] = self.name
        df.attrs.update({k: info[k] for k in ("road", "law", "engine")})
        return Simulation(df=df, metrics=json.loads(metrics), info=dict(info))

    def random_road_rms(self, road_class: str = "C", speed: float = 20.0, coherence: Optional[float] = None) -> Dict[str, float]:
        """The RMS of the standard outputs (displacements, accelerations, ISO 2631-1 Wk-weighted comfort,
        suspension deflection, dynamic tyre load) over an ISO 8608 road of class ``road_class`` (A to H)
        at ``speed`` m/s, from its spectral density (``qov freq --rms``)."""
        return dict(self._plant.random_road_rms(road_class, float(speed), coherence))


def _rebuild(origin: Tuple[str, ...], changed: Tuple[Tuple[str, float], ...]) -> Model:
    if origin[0] == "builtin":
        model = Model.builtin(origin[1])
    else:
        model = Model.from_text(origin[2], origin[1])
    return model.set(dict(changed)) if changed else model


# ---- sweeps ---------------------------------------------------------------------------------------


def _vary_specs(vary: Union[Mapping[str, object], Sequence[str]]) -> List[str]:
    """``{"ksp": (15e3, 30e3, 4)}`` or ``{"ksp": "15000:30000:4"}`` or ``["ksp=15000:30000:4"]``."""
    if isinstance(vary, Mapping):
        out = []
        for name, r in vary.items():
            if isinstance(r, str):
                out.append(f"{name}={r}")
            else:
                out.append(f"{name}=" + ":".join(repr(float(x)) if i < 2 else str(int(x)) for i, x in enumerate(r)))
        return out
    return [str(v) for v in vary]


def shard_runs(total: int, shard: Tuple[int, int]) -> range:
    """The run indices of shard ``(k, n)`` (k from 1) out of ``total``: as ``qov sweep --shard K/N``."""
    k, n = shard
    if not (1 <= k <= n):
        raise Error(f"shard {k}/{n}: K must be between 1 and N")
    return range((k - 1) * total // n, k * total // n)


def _sweep_call(model: Model, vary, metrics, road, controller, duration, dt, integrator, samples, seed, kernel, precision, shard, chunk):
    return model._plant.sweep(
        _vary_specs(vary),
        list(metrics or []),
        str(road),
        str(controller),
        float(duration),
        float(dt),
        integrator,
        samples,
        seed,
        kernel,
        precision,
        (int(shard[0]), int(shard[1])),
        chunk,
    )


def _sweep_frame(result):
    pd = _pandas()
    total, header, names, metrics, runs, values, metric_values = result
    v = np.frombuffer(values, dtype=np.float64).reshape(len(runs), len(names))
    m = np.frombuffer(metric_values, dtype=np.float64).reshape(len(runs), len(metrics))
    df = pd.DataFrame(np.hstack([v, m]), index=pd.Index(np.asarray(runs, dtype=np.int64), name="run"), columns=list(names) + list(metrics))
    df.attrs["varied"] = list(names)
    df.attrs["metrics"] = list(metrics)
    df.attrs["total_runs"] = total
    df.attrs["header"] = header
    return df


def sweep(
    model: Model,
    vary: Union[Mapping[str, object], Sequence[str]],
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
):
    """A parameter study on every core, as ``qov sweep``: one row per run (the run index as the index),
    the varied values then the metrics (NaN where undefined), the same numbers as ``qov sweep``'s CSV.

    ``vary`` maps names to ``(start, stop, count)`` (a grid, the first varying slowest) or to
    ``(start, stop)`` with ``samples`` random runs; ``shard=(k, n)`` runs only the k-th of n contiguous
    slices of the runs (``--shard K/N``), so shards concatenated in order give the whole study."""
    return _sweep_frame(_sweep_call(model, vary, metrics, road, controller, duration, dt, integrator, samples, seed, kernel, precision, shard, None))


def sweep_chunks(
    model: Model,
    vary: Union[Mapping[str, object], Sequence[str]],
    chunk_size: int = 4096,
    shard: Tuple[int, int] = (1, 1),
    **kwargs,
) -> Iterator:
    """:func:`sweep` as a stream of DataFrames of at most ``chunk_size`` runs each, in run order, so that
    a large study never holds all its rows at once (arguments as for :func:`sweep`)."""
    if int(chunk_size) < 1:
        raise Error(f"chunk_size must be at least 1, got {chunk_size}")
    start = 0
    opts = dict(metrics=None, road="bump", controller="passive", duration=5.0, dt=1e-4, integrator="rk4", samples=None, seed=None, kernel="auto", precision="f64")
    opts.update(kwargs)
    while True:
        df = _sweep_frame(
            _sweep_call(model, vary, opts["metrics"], opts["road"], opts["controller"], opts["duration"], opts["dt"], opts["integrator"], opts["samples"], opts["seed"], opts["kernel"], opts["precision"], shard, (start, start + chunk_size))
        )
        if len(df) == 0:
            return
        yield df
        start += chunk_size
        if len(df) < chunk_size:
            return
