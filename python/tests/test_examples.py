"""python/examples/notebook.py runs to the end and reports what it found."""

import subprocess
import sys
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "notebook.py"


def test_the_notebook_example_runs(tmp_path):
    result = subprocess.run(
        [sys.executable, str(EXAMPLE), "--runs", "100", "--duration", "1.5", "--out", str(tmp_path)],
        capture_output=True, text=True, stdin=subprocess.DEVNULL, timeout=600,
    )
    assert result.returncode == 0, result.stderr
    out = result.stdout
    assert "m1*z1'' = " in out
    assert "skyhook lowers the body's rms displacement by" in out
    improvement = float(out.split("rms displacement by ", 1)[1].split(" %", 1)[0])
    assert improvement > 0
    assert "sweep of 100 runs" in out
    if "python-control forced_response, largest gap" in out:
        gap = float(out.split("largest gap ", 1)[1].split(" m", 1)[0])
        assert gap < 1e-8
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        assert "no figures" in out
    else:
        assert (tmp_path / "pareto.png").stat().st_size > 0
