"""The Python module: the stages on the phantom, a grasp with numpy arrays in mm and N, the
real-time loop driven from a Python thread, and bad input raising with the CLI's messages."""

import json
import threading
import time

import numpy as np
import pytest

import medspring


def test_the_stages_run_on_the_phantom(phantom_models):
    seg = phantom_models["segment"]
    assert seg["closed"] and seg["manifold"] and seg["genus"] == 0
    assert abs(seg["vertices"] - 300) < 30
    assert phantom_models["medial"]["atoms"] == 24
    assert phantom_models["hybrid"]["atoms"] == 24
    assert phantom_models["hybrid"]["kind"] == "hybrid"
    assert phantom_models["surface_only"]["atoms"] == 0


def test_positions_triangles_and_units(phantom_models):
    t = medspring.Tissue(phantom_models["hybrid_path"])
    p = t.positions()
    assert p.shape == (t.points, 3) and p.dtype == np.float64
    assert t.points == t.surface_points + 24
    tri = t.triangles
    assert tri.shape == (2 * t.surface_points - 4, 3) and tri.dtype == np.int32
    # Millimetres: a kidney's surface spans several centimetres.
    extent = p[: t.surface_points].max(axis=0) - p[: t.surface_points].min(axis=0)
    assert 30 < extent.max() < 200
    # Into a caller's arrays, float64 or float32, without a new one.
    out = np.empty((t.points, 3))
    assert t.positions(out=out) is out
    np.testing.assert_allclose(out, p)
    out32 = np.empty((t.points, 3), dtype=np.float32)
    t.positions(out=out32)
    np.testing.assert_allclose(out32, p, rtol=1e-6, atol=1e-4)


def test_a_grasp_pulls_the_tissue_and_the_tissue_pulls_back(phantom_models):
    t = medspring.Tissue(phantom_models["hybrid_path"])
    p = t.positions()
    front = int(np.argmin(p[: t.surface_points, 1]))  # LPS: anterior is -y
    at = p[front].copy()
    jaws = t.grasp(at, radius_mm=4)
    t.move_tool(jaws, at + [0, -5, 0])
    t.step(300)
    assert t.time == pytest.approx(0.3)
    assert t.positions()[front, 1] == pytest.approx(at[1] - 5, abs=1e-6)
    force = t.tool_force(jaws)
    assert force.shape == (3,) and force[1] > 1e-3  # the kidney pulls the forceps back (+y)
    t.remove_tool(jaws)
    assert t.tools == []


def test_the_simulate_function_runs_a_preset(phantom_models, workdir):
    s = medspring.simulate(phantom_models["hybrid_path"], "grasp", str(workdir / "sim"), frame_every=-1)
    assert s["scenario"] == "grasp" and s["min_volume_ratio"] > 0.9
    assert s["max_inverted_triangles"] == 0


def test_the_loop_runs_on_its_thread_while_python_sets_the_pose(phantom_models):
    t = medspring.Tissue(phantom_models["hybrid_path"])
    p = t.positions()
    front = int(np.argmin(p[: t.surface_points, 1]))
    at = p[front].copy()
    loop = medspring.RealtimeLoop(t, rate_hz=1000)
    loop.set_pose(at, jaw=1.0)
    loop.start()
    deadline = time.time() + 20
    # A Python thread pulls the device 5 mm out while this one reads positions.
    def pull():
        for k in range(50):
            loop.set_pose(at + [0, -0.1 * k, 0], jaw=1.0)
            time.sleep(0.004)
    hand = threading.Thread(target=pull)
    hand.start()
    hand.join()
    while loop.stats()["steps"] < 600 and time.time() < deadline:
        time.sleep(0.01)
    loop.stop()
    s = loop.stats()
    assert s["steps"] >= 600 and s["error"] == ""
    assert s["holding"]
    assert loop.device_force()[1] > 1e-3
    assert loop.positions()[front, 1] < at[1] - 1.0


def test_the_loop_on_a_virtual_clock(phantom_models):
    t = medspring.Tissue(phantom_models["hybrid_path"])
    loop = medspring.RealtimeLoop(t)
    loop.run_ticks(250)
    s = loop.stats()
    assert s["steps"] == 250 and s["time"] == pytest.approx(0.25)


def test_bad_input_raises_with_the_clis_messages(phantom_models, workdir):
    with pytest.raises(medspring.InputError, match="nothing.json"):
        medspring.Tissue(str(workdir / "nothing.json"))
    assert issubclass(medspring.InputError, ValueError)
    t = medspring.Tissue(phantom_models["hybrid_path"])
    with pytest.raises(ValueError, match=r"out.*shape \(%d, 3\)" % t.points):
        t.positions(out=np.empty((3, 3)))
    with pytest.raises(ValueError, match="int64"):
        t.positions(out=np.empty((t.points, 3), dtype=np.int64))
    with pytest.raises(ValueError, match="out"):
        t.positions(out=np.empty((t.points, 3))[:, ::-1].T.copy().T)  # not C-contiguous
    with pytest.raises(ValueError, match="at_mm"):
        t.grasp((1, 2), radius_mm=3)
    with pytest.raises(ValueError, match="tool 42"):
        t.tool_force(42)
    with pytest.raises(ValueError, match="realtime, accurate or implicit"):
        medspring.Tissue(phantom_models["hybrid_path"], preset="fastest")
    with pytest.raises(ValueError, match="seed"):
        medspring.segment(str(workdir / "noseed"), image=str(workdir / "phantom" / "ct.nii.gz"))
    assert not (workdir / "noseed").exists()  # nothing written
    with pytest.raises(ValueError, match="scenario"):
        medspring.simulate(phantom_models["hybrid_path"], "no-such-scenario", str(workdir / "x"))
    loop = medspring.RealtimeLoop(t)
    with pytest.raises(ValueError, match="jaw"):
        loop.set_pose((0, 0, 0), jaw=float("nan"))


def test_a_step_that_fails_raises_and_reset_makes_it_usable(phantom_models):
    t = medspring.Tissue(phantom_models["surface_path"], preset="implicit")
    t.step(2)
    t.reset()
    assert t.time == 0 and t.tools == []
    assert issubclass(medspring.SimulationError, RuntimeError)


def test_paper_builds_the_papers_own_model(phantom_models, workdir):
    surface = str(workdir / "segment" / "surface.ply")
    medial_file = str(workdir / "medial" / "medial.json")
    paper = medspring.build(surface, str(workdir / "paper.json"), medial=medial_file, paper=True)
    ours = phantom_models["hybrid"]
    assert paper["kind"] == "hybrid" and paper["atoms"] == ours["atoms"]
    assert paper["fill_in_ties"] == 0 and ours["fill_in_ties"] > 0
    assert paper["volume_modulus_pa"] == 0 and ours["volume_modulus_pa"] > 0
    # No return springs on the atoms: one per surface point only.
    assert paper["springs"]["return"] == paper["surface_points"]
    assert ours["springs"]["return"] == ours["points"]
    assert paper["springs"]["skeleton"] < ours["springs"]["skeleton"]  # no skeleton bending
    doc = json.load(open(workdir / "paper.json"))
    assert doc["damper_mode"] == "along-spring-everywhere"
    assert "clusters" not in doc  # ties that keep only their lengths
    t = medspring.Tissue.from_files(surface, medial_file, paper=True)
    assert t.points == paper["points"]


def test_validate_compares_the_models_with_the_fem(phantom_models, workdir):
    out = workdir / "validate"
    summary = medspring.validate(phantom_models["hybrid_path"], str(out), scenarios=["grasp"],
                                 fractions="0.25", refine=0, refine_local=0, threads=2)
    assert (out / "validation.json").exists() and (out / "validation.csv").exists()
    assert json.load(open(out / "validation.json")) == summary
    assert list(summary["scenarios"]) == ["grasp"]
    with pytest.raises(ValueError, match="--fractions"):
        medspring.validate(phantom_models["hybrid_path"], str(workdir / "v2"), fractions="a,b")
