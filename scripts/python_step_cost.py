"""Python's cost per step against C++'s on the same model and solver: Tissue.step() plus
reading the positions into a caller's array, timed in Python, and the same through
bench/bench_tissue in C++, in alternating rounds (a shared machine drifts); prints JSON with
the medians and their ratio.

    PYTHONPATH=build/python python3 scripts/python_step_cost.py MODEL.json [STEPS] [ROUNDS]"""

import json
import os
import pathlib
import statistics
import subprocess
import sys
import time

import numpy as np

import medspring

ROOT = pathlib.Path(__file__).resolve().parent.parent
model = sys.argv[1]
steps = int(sys.argv[2]) if len(sys.argv) > 2 else 5000
rounds = int(sys.argv[3]) if len(sys.argv) > 3 else 5


def python_round():
    tissue = medspring.Tissue(model)
    out = np.empty((tissue.points, 3))
    tissue.step(200)
    t0 = time.perf_counter()
    for _ in range(steps):
        tissue.step()
        tissue.positions(out=out)
    return 1e6 * (time.perf_counter() - t0) / steps


def cpp_round():
    r = subprocess.run([str(ROOT / "build" / "bin" / "bench_tissue"), "--benchmark_format=json"],
                       capture_output=True, text=True, env={**os.environ, "MEDSPRING_BENCH_MODEL": model}, check=True)
    return json.loads(r.stdout)["benchmarks"][0]["real_time"]  # us


py, cpp = [], []
for _ in range(rounds):
    cpp.append(cpp_round())
    py.append(python_round())
ratios = [p / c for p, c in zip(py, cpp)]
print(json.dumps({"model": model, "steps": steps, "rounds": rounds, "cpp_us": statistics.median(cpp),
                  "python_us": statistics.median(py), "ratio": statistics.median(ratios),
                  "cpp_rounds_us": cpp, "python_rounds_us": py}, indent=2))
