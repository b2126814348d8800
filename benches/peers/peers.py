"""qov against the tools a user would otherwise pick, the same work timed in one run on this machine, printed
as ONE markdown table of medians and ratios with the machine it ran on (CPU model and cores from
/proc/cpuinfo). The rows:

1. quarter-7dof, 10 s at dt = 1e-4 over the paper's 3 cm raised-cosine bump (t0 = 0.5 s, T = 0.25 s),
   passive: `qov sim --integrator zoh` (the exact discretisation with the road interpolated linearly, every
   sample recorded, outputs derived) against `scipy.signal.lsim` and python-control's `forced_response` on the
   same A, Bw, C, Dw (both also discretise exactly with a linearly interpolated input and return every
   output). ns per step.
2. The same with classical skyhook, csky = 5000 Ns/m: `qov sim` (RK4, force held over each step, every
   sample recorded) against a numpy RK4 loop of the same algorithm (states recorded into a preallocated
   array) and `scipy.integrate.solve_ivp` (RK45, max_step = dt, output on the same grid, the controller in
   the right-hand side), and numba's `@njit` of the numpy loop (the same algorithm compiled, the state
   recorded into a preallocated array; timed after a first call that compiles it, whose time is given).
   ns per step.
3. Linear transmissibility, 2000 log-spaced frequencies 0.1-100 Hz, every output (15) to the road:
   `qov freq --points 2000 --timing` against python-control's `frequency_response`. ns per frequency.
4. The controller-in-the-loop skyhook sine sweep, 400 log-spaced frequencies 0.1-20 Hz: `qov freq
   --controller skyhook --timing` on all cores against a numpy loop of the same algorithm on every 50th
   frequency (8 of the 400), its time scaled by 400/8. Wall seconds.
5. A 10 000-run sweep (csky x ksp, 100 x 100, 1 s at dt = 1e-3, skyhook): run-steps per second, from
   `qov sweep ... --timing` (one JSON line on stderr, the median of 5 commands) or, where the binary has
   no --timing, the whole command's wall time (said so in the row); then the same in f32
   (`--precision f32`). Beside the f64 row the same work in numba (`@njit(parallel=True)`, `prange` over
   the runs on every core) and in JAX (one `jax.jit` program over all the runs as arrays, `jax.lax.scan`
   over the samples, f64 on the CPU), both computing qov's default metrics (fast.py says how), timed after
   their compile (given beside), median of 5 calls.

qov's times are the command's own timing of the work (`--timing`), not process start-up or model loading:
each command repeats its work 5 times in one process (`--repeat`, the later calls recording into the
memory the earlier ones used, as a program simulating run after run would) and reports the median, and
the row gives the median command of 5; the Python tools are timed call after call in one interpreter,
medians of 5 (the numpy loop of 3, solve_ivp and the sine-sweep subset of 1). Each qov row also gives
its first call, which pays for the fresh memory a new process touches. The qov simulation rows
also give the step loop alone (`loop_ns_per_step`, without the end-of-run pass that derives accelerations
and outputs). The skyhook peers record only the state, so that row's ratio is taken on the step loop,
which records the state at every step too, with the ratio of the whole run (outputs derived) beside it;
lsim and forced_response return the outputs, so the passive row's ratio is the whole run's. The last
column gives, per work, qov's ratio against the strongest (fastest) peer of that work. After the table,
the checks that the tools computed the same thing; the compiled peers' checks against qov have stated
tolerances, and the script exits with status 1 (after printing the table) if one of them fails. A peer
that cannot be imported (numba, JAX) has its rows say so and is skipped.
"""

import json
import subprocess
import sys
import time

import math
import os
import statistics
import tempfile

import control
import numpy as np
import scipy
from scipy import signal
from scipy.integrate import solve_ivp

import fast

QOV = sys.argv[1] if len(sys.argv) > 1 else "target/release/qov"
DT, DURATION, CSKY = 1e-4, 10.0, 5000.0
H, T0, T = 0.03, 0.5, 0.25
STEPS = int(round(DURATION / DT))


def qov(*args, env=None):
    run = subprocess.run([QOV, *args], check=True, capture_output=True, text=True, env=env)
    return json.loads(run.stdout)


ss = qov("ss", "quarter-7dof", "--format", "json")
A = np.array(ss["A"])
BU = np.array(ss["Bu"])[:, 0]
BW = np.array(ss["Bw"])[:, 0]
states = ss["states"]
VS, VU, ZSP = states.index("zsp_dot"), states.index("zu_dot"), states.index("zsp")


def road(t):
    if t < T0 or t > T0 + T:
        return 0.0
    return 0.5 * H * (1.0 - np.cos(2.0 * np.pi * (t - T0) / T))


def skyhook(x):
    vs, vu = x[VS], x[VU]
    return CSKY * vs if vs * (vs - vu) > 0.0 else 0.0


def numpy_rk4():
    x = np.zeros(A.shape[0])
    out = np.empty((STEPS + 1, A.shape[0]))
    out[0] = x
    for n in range(STEPS):
        t = n * DT
        u = skyhook(x)
        w0, w1, w2 = road(t), road(t + 0.5 * DT), road(t + DT)
        k1 = A @ x + BU * u + BW * w0
        k2 = A @ (x + 0.5 * DT * k1) + BU * u + BW * w1
        k3 = A @ (x + 0.5 * DT * k2) + BU * u + BW * w1
        k4 = A @ (x + DT * k3) + BU * u + BW * w2
        x = x + DT / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        out[n + 1] = x
    return out


def rhs(t, x):
    return A @ x + BU * skyhook(x) + BW * road(t)


def scipy_fixed():
    grid = np.linspace(0.0, DURATION, STEPS + 1)
    # Default tolerances: with max_step = dt the step is dt nearly everywhere (tighter tolerances only
    # add rejected steps at the controller's switching instants).
    return solve_ivp(rhs, (0.0, DURATION), np.zeros(A.shape[0]), method="RK45", max_step=DT, t_eval=grid)


def timed(f, repeat):
    """The median wall time of `repeat` calls of f, and the last result."""
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = f()
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def median_run(args, key, repeat=5, env=None):
    """The run of `qov *args` with the median of key(run)."""
    runs = sorted((qov(*args, env=env) for _ in range(repeat)), key=key)
    return runs[len(runs) // 2]


# --repeat: each qov command times its work REPEAT times in one process and reports the median, as the
# Python tools are timed call after call in one interpreter; the first (cold) call is reported beside it.
REPEAT = 5
SIM = ["sim", "quarter-7dof", "--road", "bump", "--duration", str(DURATION), "--dt", str(DT), "--format",
       "json", "--timing", "--repeat", str(REPEAT)]
ROWS = []
CHECKS = []
# The compiled peers' agreement checks that failed (the script exits with status 1 after the table).
FAILED = []


def row(work, qov_text, peer, peer_text, ratio, target, value=None):
    """A row of the table; `value` is qov's ratio against this peer as a number (the peer's time over
    qov's, or qov's rate over the peer's), from which the last column picks the strongest peer."""
    ROWS.append((work, qov_text, peer, peer_text, ratio, target, value))


def check(text, difference, tolerance):
    """A compiled peer's agreement with qov: `difference` within `tolerance`, said in the check."""
    ok = difference <= tolerance
    CHECKS.append(f"{text}: {difference:.1e} (tolerance {tolerance:.0e}) {'ok' if ok else 'FAILED'}")
    if not ok:
        FAILED.append(text)


def skipped(peer, error):
    """A compiled peer that cannot be imported: said on stderr and in the checks."""
    print(f"peers.py: skipping the {peer} rows: {error}", file=sys.stderr)
    CHECKS.append(f"{peer}: skipped ({error})")


def bump_input():
    t = np.linspace(0.0, DURATION, STEPS + 1)
    u = np.where((t >= T0) & (t <= T0 + T), 0.5 * H * (1.0 - np.cos(2.0 * np.pi * (t - T0) / T)), 0.0)
    return t, u


def passive():
    q = median_run(SIM + ["--integrator", "zoh"], lambda r: r["timing"]["ns_per_step"])
    q_ns, q_loop = q["timing"]["ns_per_step"], q["timing"].get("loop_ns_per_step")
    q_first = q["timing"].get("first_ns_per_step")
    t, u = bump_input()
    system = (A, BW.reshape(-1, 1), C, DW.reshape(-1, 1))
    t_lsim, (_, y_lsim, _) = timed(lambda: signal.lsim(system, u, t), 5)
    pc = control.ss(*system)
    t_fr, r_fr = timed(lambda: control.forced_response(pc, t, u), 5)
    work = "10 s quarter-7dof, passive, dt 1e-4, every step recorded, outputs derived"
    loop = f" (loop {q_loop:.0f})" if q_loop is not None else ""
    cold = f"; first call {q_first:.0f}" if q_first is not None else ""
    q_text = f"{q_ns:.0f} ns/step{loop}{cold}"
    for peer, seconds in [("scipy.signal.lsim", t_lsim), ("python-control forced_response", t_fr)]:
        ns = seconds * 1e9 / STEPS
        row(work, q_text, peer, f"{ns:,.0f} ns/step", f"{ns / q_ns:,.0f}x", ">= 50x", ns / q_ns)
    zsp = OUTPUTS.index("zsp")
    CHECKS.append(f"passive zsp peak: qov {q['metrics']['zsp']['peak']:.8f} m, lsim "
                  f"{np.abs(y_lsim[:, zsp]).max():.8f} m, forced_response "
                  f"{np.abs(np.asarray(r_fr.outputs)[zsp]).max():.8f} m")


def skyhook_rows():
    q = median_run(SIM + ["--controller", "skyhook", "--variant", "classical", "--csky", str(CSKY)],
                   lambda r: r["timing"]["ns_per_step"])
    q_ns, q_loop = q["timing"]["ns_per_step"], q["timing"].get("loop_ns_per_step")
    q_first = q["timing"].get("first_ns_per_step")
    q_peak = q["metrics"]["zsp"]["peak"]
    t_np, x_np = timed(numpy_rk4, 3)
    t_fixed, s_fixed = timed(scipy_fixed, 1)
    # The peers record the state at every step and nothing else: the like-for-like qov figure is its
    # step loop, which records the state (and time, road and force) at every step. The ratio with the
    # accelerations and outputs derived too is given beside it.
    like = q_loop if q_loop is not None else q_ns
    work = "the same with skyhook (csky 5000), RK4, every step's state recorded"
    cold = f"; first call {q_first:.0f}" if q_first is not None else ""
    q_text = f"{like:.0f} ns/step (with outputs derived {q_ns:.0f}{cold})"
    for peer, seconds, target in [("numpy RK4 loop", t_np, ">= 300x"),
                                  ("scipy solve_ivp RK45, max_step = dt", t_fixed, ">= 1000x")]:
        ns = seconds * 1e9 / STEPS
        row(work, q_text, peer, f"{ns:,.0f} ns/step", f"{ns / like:,.0f}x ({ns / q_ns:,.0f}x)", target,
            ns / like)
    numba_rk4_row(work, q_text, like, q_ns, q_peak, x_np)
    CHECKS.append(f"skyhook zsp peak: qov {q_peak:.8f} m, numpy {np.abs(x_np[:, ZSP]).max():.8f} m, "
                  f"solve_ivp {np.abs(s_fixed.y[ZSP]).max():.8f} m ({s_fixed.nfev} f-evals; its controller "
                  f"switches continuously, qov's and numpy's once per step)")


def numba_rk4_row(work, q_text, like, q_ns, q_peak, x_np):
    """The numpy loop's algorithm compiled by numba's @njit: timed after the call that compiles it."""
    peer = "numba @njit RK4 loop"
    if fast.numba is None:
        row(work, q_text, peer, "skipped: numba cannot be imported", "", "")
        skipped("numba", fast.NUMBA_ERROR)
        return
    args = (A, BU, BW, CSKY, DT)
    start = time.perf_counter()
    fast.numba_rk4(*args, 10, VS, VU, H, T0, T)
    compile_s = time.perf_counter() - start
    t_nb, x_nb = timed(lambda: fast.numba_rk4(*args, STEPS, VS, VU, H, T0, T), 5)
    ns = t_nb * 1e9 / STEPS
    row(work, q_text, f"{peer} (numba {fast.numba.__version__}; compile {compile_s:.1f} s, excluded)",
        f"{ns:,.0f} ns/step", f"{ns / like:,.1f}x ({ns / q_ns:,.1f}x)", "", ns / like)
    peak = np.abs(x_nb[:, ZSP]).max()
    check(f"skyhook zsp peak, numba {peak:.10f} m against qov {q_peak:.10f} m, relative difference",
          abs(peak - q_peak) / abs(q_peak), 1e-8)
    check("skyhook states, numba against the numpy loop, largest difference relative to the largest |state|",
          float(np.max(np.abs(x_nb - x_np)) / np.max(np.abs(x_np))), 1e-12)


C = np.array(ss["C"])
DW = np.array(ss["Dw"])[:, 0]
OUTPUTS = ss["outputs"]


def linear_response():
    """qov against python-control: 2000 frequencies, every output's response to the road."""
    points = 2000
    q = median_run(["freq", "quarter-7dof", "--from", "0.1", "--to", "100", "--points", str(points),
                    "--format", "json", "--timing", "--repeat", str(REPEAT)],
                   lambda r: r["timing"]["passive"]["ns_per_frequency"])
    q_ns = q["timing"]["passive"]["ns_per_frequency"]
    q_first = q["timing"]["passive"].get("first_ns_per_frequency")
    omega = 2.0 * np.pi * np.array(q["frequency_hz"])
    system = control.ss(A, BW.reshape(-1, 1), C, DW.reshape(-1, 1))
    seconds, response = timed(lambda: control.frequency_response(system, omega), 5)
    pc_ns = seconds * 1e9 / points
    data = response.frdata if hasattr(response, "frdata") else response.fresp
    mag = np.abs(np.asarray(data)).reshape(len(OUTPUTS), points)
    q_zsp = np.array(q["transmissibility"]["zsp"])
    worst = float(np.max(np.abs(mag[OUTPUTS.index("zsp")] - q_zsp) / q_zsp))
    cold = f" (first call {q_first:.0f})" if q_first is not None else ""
    row(f"linear transmissibility, 2000 frequencies, {len(OUTPUTS)} outputs", f"{q_ns:.0f} ns/frequency{cold}",
        f"python-control {control.__version__} frequency_response", f"{pc_ns:,.0f} ns/frequency",
        f"{pc_ns / q_ns:,.0f}x", ">= 50x", pc_ns / q_ns)
    CHECKS.append(f"transmissibility: largest relative difference of |zsp/zr| to python-control {worst:.1e}")


def sine_sweep_point(f, amplitude=0.015, max_dt=1e-4, min_steps=200, tol=1e-6, multiples=12,
                     max_duration=60.0, min_periods=20):
    """One frequency of the controller-in-the-loop sweep: qov's algorithm, in numpy."""
    period = 1.0 / f
    n = max(min_steps, math.ceil(period / max_dt * (1.0 - 1e-12)))
    dt = period / n
    w = 2.0 * np.pi * f
    x = np.zeros(A.shape[0])
    phases = np.arange(2 * n) * (np.pi / n)
    table_s, table_c = np.sin(phases), np.cos(phases)

    def road(j):
        k = j % (2 * n)
        return amplitude * table_s[k], amplitude * w * table_c[k]

    def step(i, x):
        w0, _ = road(2 * i)
        u = skyhook(x)
        w1, _ = road(2 * i + 1)
        w2, _ = road(2 * i + 2)
        k1 = A @ x + BU * u + BW * w0
        k2 = A @ (x + 0.5 * dt * k1) + BU * u + BW * w1
        k3 = A @ (x + 0.5 * dt * k2) + BU * u + BW * w1
        k4 = A @ (x + dt * k3) + BU * u + BW * w2
        return x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4), u, w0

    starts = [x.copy()]
    previous = [math.nan] * multiples
    in_tol = [0] * multiples
    periods, found, steps = 0, None, 0
    while found is None:
        lo, hi = np.full_like(x, np.inf), np.full_like(x, -np.inf)
        for i in range(n):
            lo, hi = np.minimum(lo, x), np.maximum(hi, x)
            x, _, _ = step(i, x)
        steps += n
        periods += 1
        starts = (starts + [x.copy()])[-(multiples + 1):]
        amp = 0.5 * (hi - lo)
        largest = [amp[0::2].max(), amp[1::2].max()]
        floor = np.array([1e-9 * largest[j % 2] for j in range(len(x))])
        scale = np.maximum(amp, floor)
        for m in range(1, multiples + 1):
            if len(starts) < m + 1:
                break
            d = float(np.max(np.abs(starts[-1] - starts[-1 - m]) / scale))
            last = previous[m - 1]
            if not math.isnan(last):
                ratio = min(d / last, 0.999) if last > 0 else 0.999
                in_tol[m - 1] = in_tol[m - 1] + 1 if d / (1.0 - ratio) <= tol else 0
                if found is None and in_tol[m - 1] >= 2:
                    found = m
            previous[m - 1] = d
        if found is None and periods * period >= max_duration and periods >= min_periods:
            found = 0
    m = max(found, 1)
    ys = []
    for _ in range(m):
        for i in range(n):
            x_before = x
            x, u, w0 = step(i, x)
            ys.append(C[ZSP_OUT] @ x_before + DW[ZSP_OUT] * w0)
    steps += m * n
    ys = np.array(ys)
    return 0.5 * (ys.max() - ys.min()) / amplitude, steps


ZSP_OUT = OUTPUTS.index("zsp")


def sine_sweep():
    grid = qov("freq", "quarter-7dof", "--format", "json")["frequency_hz"]
    subset = grid[::50]
    q = median_run(["freq", "quarter-7dof", "--controller", "skyhook", "--format", "json", "--timing"],
                   lambda r: r["timing"]["skyhook"]["seconds"], repeat=3)["timing"]["skyhook"]
    q_subset = qov("freq", "quarter-7dof", "--controller", "skyhook", "--at", ",".join(map(str, subset)),
                   "--format", "json", "--timing")
    start = time.perf_counter()
    results = [sine_sweep_point(f) for f in subset]
    py = time.perf_counter() - start
    py_steps = sum(s for _, s in results)
    py_400 = py * len(grid) / len(subset)
    q_zsp = q_subset["transmissibility"]["zsp"]
    worst = max(abs(r - z) / z for (r, _), z in zip(results, q_zsp))
    row("400-point skyhook sine sweep (controller in the loop)",
        f"{q['seconds']:.2f} s on {q['threads']} threads ({q['steps'] / 1e6:.1f} M steps)",
        f"the same algorithm as a numpy loop ({len(subset)} frequencies x {len(grid) // len(subset)})",
        f"{py_400:,.0f} s", f"{py_400 / q['seconds']:,.0f}x", "", py_400 / q["seconds"])
    CHECKS.append(f"sine sweep: python {py:.1f} s on {len(subset)} frequencies ({py_steps / 1e6:.2f} M steps); "
                  f"largest relative difference of |zsp/zr| to qov on them {worst:.1e}")


def sweep(precision="f64"):
    """10 000 runs, csky x ksp: run-steps per second, from --timing where the binary has it; with
    `precision` f32 the batched kernel in f32 (`--precision f32`, 16 runs per step)."""
    args = [QOV, "sweep", "quarter-7dof", "--controller", "skyhook", "--vary", "csky=1000:8000:100",
            "--vary", "ksp=15000:30000:100", "--duration", "1", "--dt", "1e-3", "--out", os.path.join(tempfile.mkdtemp(), "sweep.csv")]
    if precision != "f64":
        args += ["--precision", precision]
    runs = []
    for _ in range(5):
        done = subprocess.run(args + ["--timing"], capture_output=True, text=True)
        if done.returncode != 0:
            break
        line = [x for x in done.stderr.splitlines() if x.startswith("{")][-1]
        runs.append(json.loads(line))
    if runs:
        r = sorted(runs, key=lambda r: r["run_steps_per_second"])[len(runs) // 2]
        text = (f"{r['run_steps_per_second']:.2e} run-steps/s ({r['runs']} runs x {r['steps_per_run']} steps, "
                f"{r['seconds']:.3f} s, {r['threads']} threads, kernel {r['kernel']} "
                f"{r.get('precision', 'f64')}; median of {len(runs)})")
    elif precision != "f64":
        return  # a binary without --precision
    else:
        walls = []
        for _ in range(3):
            start = time.perf_counter()
            subprocess.run(args, check=True, capture_output=True)
            walls.append(time.perf_counter() - start)
        wall = statistics.median(walls)
        text = (f"{10_000 * 1000 / wall:.2e} run-steps/s (whole command's wall time {wall:.2f} s: this "
                f"binary has no `sweep --timing`)")
    what = "`qov sweep`, 10 000 runs csky x ksp, 1 s at dt 1e-3"
    if precision != "f64":
        what += f", `--precision {precision}`"
    row(what, text, "", "", "", ">= 1e8 run-steps/s")
    if precision == "f64":
        rate = r["run_steps_per_second"] if runs else 10_000 * 1000 / wall
        compiled_sweeps(what, f"{rate:.2e} run-steps/s", rate, args[args.index("--out") + 1])
    else:
        SWEEP_F32.append((what, r["run_steps_per_second"]))


# The f32 sweep row's work and qov's rate, for its ratio against the strongest (f64) peer.
SWEEP_F32 = []
# The sweep peers' rates, by name.
SWEEP_PEERS = {}


def sweep_problem(csv_path):
    """The sweep qov ran (its runs' csky and ksp from its CSV) as arrays for the compiled peers, and
    qov's metrics in fast.METRICS' order."""
    with open(csv_path) as f:
        lines = [line.strip() for line in f if line.strip() and not line.startswith("#")]
    header = lines[0].split(",")
    data = np.array([[float(v) if v else math.nan for v in line.split(",")] for line in lines[1:]])
    col = {name: k for k, name in enumerate(header)}
    tyre = [name for name in header if name.endswith(".rms_dynamic_load")]
    names = fast.METRICS[:4] + tyre + fast.METRICS[5:]
    q_metrics = data[:, [col[name] for name in names]]
    # A is affine in ksp (one spring between the chassis and the wheel): A0 + ksp dA, from `qov ss`.
    a_at = {k: np.array(qov("ss", "quarter-7dof", "--set", f"ksp={k}", "--format", "json")["A"])
            for k in (15000.0, 20000.0, 30000.0)}
    dA = (a_at[30000.0] - a_at[15000.0]) / 15000.0
    A0 = a_at[15000.0] - 15000.0 * dA
    affine = float(np.max(np.abs(A0 + 20000.0 * dA - a_at[20000.0])) / np.max(np.abs(a_at[20000.0])))
    if affine > 1e-12:
        raise SystemExit(f"peers.py: A is not affine in ksp ({affine:.1e}); the sweep peers assume it is")
    problem = fast.Problem(A0, dA, BU, BW, C, DW, OUTPUTS, states, data[:, col["csky"]], data[:, col["ksp"]],
                           steps=1000, dt=1e-3, h=H, t0=T0, T=T)
    return problem, q_metrics, names


def agreement(peer, metrics, q_metrics, names, tolerance=1e-8):
    """The largest difference of any run's metric to qov's, relative to the metric's largest magnitude
    over the runs."""
    worst, which = 0.0, names[0]
    for k, name in enumerate(names):
        scale = np.max(np.abs(q_metrics[:, k]))
        d = float(np.max(np.abs(metrics[:, k] - q_metrics[:, k])) / scale)
        if not d <= worst:
            worst, which = d, name
    check(f"sweep, {peer} against qov's CSV, every run's {len(names)} metrics ({', '.join(names)}): the largest "
          f"difference relative to the metric's largest magnitude over the runs (at {which})", worst, tolerance)


def compiled_sweeps(what, q_text, q_rate, csv_path):
    """The sweep in numba (prange over the runs) and JAX (one jitted program over all of them)."""
    if fast.numba is None and fast.jax is None:
        problem = None
    else:
        problem, q_metrics, names = sweep_problem(csv_path)
    run_steps = None if problem is None else len(problem.csky) * problem.steps
    peer = "numba @njit(parallel=True), prange over the runs"
    if fast.numba is None:
        row(what, q_text, peer, "skipped: numba cannot be imported", "", "")
        skipped("numba", fast.NUMBA_ERROR)
    else:
        start = time.perf_counter()
        fast.numba_sweep(problem, runs=2)
        compile_s = time.perf_counter() - start
        seconds, metrics = timed(lambda: fast.numba_sweep(problem), 5)
        rate = run_steps / seconds
        SWEEP_PEERS["numba"] = rate
        row(what, q_text, f"{peer} (numba {fast.numba.__version__}, {fast.numba.get_num_threads()} threads; "
            f"compile {compile_s:.1f} s, excluded)", f"{rate:.2e} run-steps/s ({seconds:.3f} s)",
            f"{q_rate / rate:,.1f}x", "", q_rate / rate)
        agreement("numba", metrics, q_metrics, names)
    peer = "JAX jit + lax.scan, the runs as batched matrices (lax.map over blocks of 250), f64 CPU"
    if fast.jax is None:
        row(what, q_text, peer, "skipped: jax cannot be imported", "", "")
        skipped("jax", fast.JAX_ERROR)
    else:
        start = time.perf_counter()
        chunk = 250 if len(problem.csky) % 250 == 0 else None
        compiled, jargs = fast.jax_sweep(problem, chunk)
        compile_s = time.perf_counter() - start
        seconds, metrics = timed(lambda: compiled(*jargs).block_until_ready(), 5)
        rate = run_steps / seconds
        SWEEP_PEERS["jax"] = rate
        import jaxlib

        row(what, q_text, f"{peer} (jax {fast.jax.__version__}, jaxlib {jaxlib.__version__}; compile "
            f"{compile_s:.1f} s, excluded)", f"{rate:.2e} run-steps/s ({seconds:.3f} s)",
            f"{q_rate / rate:,.1f}x", "", q_rate / rate)
        agreement("JAX", np.asarray(metrics).T, q_metrics, names)


def machine():
    model, cores = "unknown CPU", 0
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name") and model == "unknown CPU":
                model = line.split(":", 1)[1].strip()
            if line.startswith("processor"):
                cores += 1
    return f"{model}, {cores} cores (logical, /proc/cpuinfo)"


def versions():
    text = f"numpy {np.__version__}, scipy {scipy.__version__}, python-control {control.__version__}"
    if fast.numba is not None:
        text += f", numba {fast.numba.__version__}"
    if fast.jax is not None:
        import jaxlib

        text += f", jax {fast.jax.__version__} (jaxlib {jaxlib.__version__})"
    return text + f", Python {sys.version.split()[0]}"


def strongest():
    """Per work: qov's ratio against its strongest peer (the smallest ratio) and that peer's name."""
    best = {}
    for work, _, peer, _, _, _, value in ROWS:
        if value is not None and (work not in best or value < best[work][0]):
            best[work] = (value, peer.split(" (")[0])
    for work, rate in SWEEP_F32:
        # The peers run in f64: qov's f32 rate against the strongest f64 peer.
        if SWEEP_PEERS:
            name, peer_rate = max(SWEEP_PEERS.items(), key=lambda kv: kv[1])
            best[work] = (rate / peer_rate, f"{name}, in f64")
    return best


def print_table():
    print(f"Machine: {machine()}; {versions()}.")
    print()
    best = strongest()
    print("| work | qov | peer | peer's time | ratio | target | against the strongest peer |")
    print("|---|---|---|---|---|---|---|")
    for r in ROWS:
        b = best.get(r[0])
        text = f"{b[0]:,.1f}x ({b[1]})" if b else ""
        print("| " + " | ".join(r[:6]) + f" | {text} |")
    print()
    for c in CHECKS:
        print(f"- {c}")


if __name__ == "__main__":
    passive()
    skyhook_rows()
    linear_response()
    sine_sweep()
    sweep()
    sweep("f32")
    print_table()
    if FAILED:
        print(f"peers.py: {len(FAILED)} agreement check(s) failed: " + "; ".join(FAILED), file=sys.stderr)
        sys.exit(1)
