"""The paper's 7-DOF quarter car with a seated passenger, notebook-style: run it as a script, or paste
its cells (`# %%`) into Jupyter.

    python python/examples/notebook.py [--runs N] [--no-plots] [--out DIR]

It loads the model, shows Newton's equations, compares passive and skyhook on the bump and in
frequency (against python-control), runs a parameter sweep and finds its Pareto front of comfort against
road holding. With matplotlib installed it draws the figures into --out (default: the current folder).
"""

# %%
import argparse
import sys
from pathlib import Path

import numpy as np

import qov

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--runs", type=int, default=10_000, help="runs of the sweep (a square grid; default 10 000)")
parser.add_argument("--no-plots", action="store_true", help="skip the figures even with matplotlib")
parser.add_argument("--out", type=Path, default=Path("."), help="folder for the figures")
parser.add_argument("--duration", type=float, default=3.0, help="simulated seconds per run")
args = parser.parse_args()

try:
    if args.no_plots:
        raise ImportError
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    plt = None

# %% The model and its equations
model = qov.Model.builtin("quarter-7dof")
print(model)
print("Newton's equations:")
print(model.equations().text)  # in Jupyter, `model.equations()` alone shows them typeset

# %% Passive against skyhook on the bump
passive = model.simulate(road="bump", controller="passive", duration=args.duration, dt=1e-4)
skyhook = model.simulate(road="bump", controller="skyhook:csky=2500", duration=args.duration, dt=1e-4)
for name, run in [("passive", passive), ("skyhook", skyhook)]:
    m = run.metrics["metrics"]
    print(f"{name:8s} head z1 rms {m['z1']['rms']:.3e} m, body zsp peak {m['zsp']['peak']:.3e} m")
improvement = 1 - skyhook.metrics["metrics"]["zsp"]["rms"] / passive.metrics["metrics"]["zsp"]["rms"]
print(f"skyhook lowers the body's rms displacement by {100 * improvement:.1f} %")

# %% The passive run against python-control
try:
    import control
except ImportError:
    control = None
if control is not None:
    s = model.ss()
    t = passive.df.index.to_numpy()
    u = np.zeros((len(s.inputs), len(t)))
    u[s.inputs.index("zr")] = passive.df["zr"].to_numpy()
    reference = control.forced_response(model.to_control(), T=t, U=u).outputs[s.outputs.index("z1")]
    gap = np.abs(passive.df["z1"].to_numpy() - reference).max()
    print(f"passive head displacement: qov against python-control forced_response, largest gap {gap:.2e} m")
    poles = np.sort_complex(model.to_control().poles())
    print(f"python-control's poles equal qov's modes to {np.max(np.abs(poles - np.sort_complex(model.poles())) / np.abs(poles)):.1e}")

# %% In frequency: the linear (passive) transmissibility
f = np.logspace(-1, np.log10(20), 200)
response = np.abs(model.freq(f))
peak_hz = response["z1"].idxmax()
print(f"head transmissibility peaks at {peak_hz:.2f} Hz ({response['z1'].max():.2f} m/m)")

# %% A sweep: comfort against road holding
side = max(2, int(round(np.sqrt(args.runs))))
study = qov.sweep(
    model,
    vary={"ksp": (10e3, 40e3, side), "csky": (500.0, 6e3, side)},
    metrics=["z1.rms_acceleration", "tyre_force.rms"],
    controller="skyhook",
    duration=args.duration,
    dt=1e-3,
)
comfort, holding = study.columns[-2], study.columns[-1]
points = study[[comfort, holding]].to_numpy()
order = np.lexsort((points[:, 1], points[:, 0]))
front, best = [], np.inf
for i in order:  # sorted by comfort: a run is on the front when its road holding beats every better-comfort run
    if points[i, 1] < best:
        front.append(i)
        best = points[i, 1]
pareto = study.iloc[front]
print(f"sweep of {len(study)} runs; {len(pareto)} on the Pareto front of {comfort} against {holding}")
print(pareto.head(5).to_string())

# %% Figures
if plt is None:
    print("matplotlib is not installed (or --no-plots): no figures")
    sys.exit(0)
args.out.mkdir(parents=True, exist_ok=True)
fig, ax = plt.subplots(2, 1, figsize=(7, 6))
for name, run in [("passive", passive), ("skyhook", skyhook)]:
    ax[0].plot(run.df.index, run.df["z1"], label=name)
ax[0].set(xlabel="time, s", ylabel="head z1, m", title="bump")
ax[0].legend()
ax[1].loglog(response.index, response["z1"])
ax[1].set(xlabel="frequency, Hz", ylabel="|z1/zr|", title="passive transmissibility")
fig.tight_layout()
fig.savefig(args.out / "bump_and_frequency.png")
fig, ax = plt.subplots(figsize=(6, 5))
ax.scatter(study[comfort], study[holding], s=2, alpha=0.3, label="runs")
ax.plot(pareto[comfort], pareto[holding], "r.-", label="Pareto front")
ax.set(xlabel=comfort, ylabel=holding)
ax.legend()
fig.savefig(args.out / "pareto.png")
print(f"figures in {args.out}")
