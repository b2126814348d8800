"""The cost of calling qov from Python: a 1-step and a 10 s simulation of the 7-DOF model, through the
Python package, against the same run's time inside the Rust library (`run.info["seconds"]`, which the
library measures around the integration) and against the `qov sim` command line (a process per run).

    python python/benches/overhead.py [--cli target/release/qov] [--repeat 20]

Build the package in release mode for meaningful numbers (`pip install ./python`).
"""

import argparse
import shutil
import statistics
import subprocess
import time

import qov

parser = argparse.ArgumentParser()
parser.add_argument("--cli", default=shutil.which("qov"), help="the qov binary (default: qov on PATH)")
parser.add_argument("--repeat", type=int, default=20)
args = parser.parse_args()

model = qov.Model.builtin("quarter-7dof")


def measure(duration, every, repeat):
    wall, inside = [], []
    for _ in range(repeat):
        t = time.perf_counter()
        run = model.simulate(road="bump", duration=duration, dt=1e-4, every=every)
        wall.append(time.perf_counter() - t)
        inside.append(run.info["seconds"])
    return statistics.median(wall), statistics.median(inside), len(run.df)


def cli(duration, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        subprocess.run([args.cli, "sim", "quarter-7dof", "--duration", str(duration), "--dt", "0.0001", "--format", "json"],
                       check=True, stdout=subprocess.DEVNULL, stdin=subprocess.DEVNULL)
        times.append(time.perf_counter() - t)
    return statistics.median(times)


print("case                               python call   rust run   overhead   rows   qov sim (process)")
for label, duration, every, repeat in [
    ("1 step", 1e-4, 1, args.repeat * 10),
    ("10 s, every step in the DataFrame", 10.0, 1, max(3, args.repeat // 4)),
    ("10 s, every 100th step", 10.0, 100, max(3, args.repeat // 4)),
]:
    wall, inside, rows = measure(duration, every, repeat)
    line = f"{label:34s} {wall * 1e3:9.3f} ms {inside * 1e3:8.3f} ms {(wall - inside) * 1e3:7.3f} ms {rows:6d}"
    if args.cli:
        line += f"   {cli(duration, max(3, repeat // 10)) * 1e3:9.3f} ms"
    print(line)
