"""The pipeline on medspring's kidney phantom, then a grasp pulled out in a Python loop, with a
plot of the reaction force against the jaws' displacement.

    python3 examples/python/grasp_phantom.py OUT_FOLDER
(with PYTHONPATH=build/python in the source tree, or after `cmake --install`)."""

import pathlib
import sys

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt
import numpy as np

import medspring

out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "grasp_phantom")
info = medspring.phantom(str(out / "phantom"))
seed = ",".join(str(v) for v in info["kidney_center_lps_mm"])
summary = medspring.pipeline(str(out / "pipeline"), image=str(out / "phantom" / "ct.nii.gz"), seed_lps=seed,
                             reference=str(out / "phantom" / "mask.nii.gz"),
                             scenarios=["global-force"], frame_every=-1)
print("pipeline: Dice %.3f, global-force lowest volume ratio %.3f" %
      (summary["segment"]["dice"],
       summary["scenarios"]["global-force"]["hybrid"]["min_volume_ratio"]))

tissue = medspring.Tissue(str(out / "pipeline" / "hybrid.json"))
positions = tissue.positions()
front = int(np.argmin(positions[: tissue.surface_points, 1]))  # LPS: anterior is -y
at = positions[front].copy()
jaws = tissue.grasp(at, radius_mm=4)
pulled, force = [], []
for ms in range(1, 1001):  # 1 kHz for one simulated second, the jaws 8 mm out by 0.8 s
    d = 8.0 * min(1.0, ms / 800.0)
    tissue.move_tool(jaws, at + [0, -d, 0])
    tissue.step()
    pulled.append(d)
    force.append(tissue.tool_force(jaws)[1])
print("at %.1f mm out the kidney pulls back with %.3f N" % (pulled[-1], force[-1]))

fig, ax = plt.subplots(figsize=(6, 4))
ax.plot(pulled, force, label="hybrid model, grasp at the anterior pole")
ax.set_xlabel("jaws' displacement (mm)")
ax.set_ylabel("reaction force (N)")
ax.set_title("Grasp on the kidney phantom")
ax.legend()
fig.tight_layout()
fig.savefig(out / "force_displacement.png", dpi=100)
print("plot:", out / "force_displacement.png")
sys.exit(0 if force[-1] > 0 else 1)
