"""Shared fixtures: the phantom through segment, medial and build, made once per session."""

import os
import pathlib
import tempfile

import pytest

import medspring


@pytest.fixture(scope="session")
def workdir():
    root = os.environ.get("MEDSPRING_TEST_TMP")
    if root:
        pathlib.Path(root).mkdir(parents=True, exist_ok=True)
    return pathlib.Path(tempfile.mkdtemp(prefix="medspring-py-", dir=root))


@pytest.fixture(scope="session")
def phantom_models(workdir):
    """The phantom's hybrid and surface-only model files, by the stage functions."""
    info = medspring.phantom(str(workdir / "phantom"))
    seed = ",".join(str(v) for v in info["kidney_center_lps_mm"])
    seg = medspring.segment(str(workdir / "segment"), image=str(workdir / "phantom" / "ct.nii.gz"),
                            seed_lps=seed, vertices=300)
    med = medspring.medial(str(workdir / "medial"), mask=str(workdir / "segment" / "mask.nii.gz"),
                           surface=str(workdir / "segment" / "surface.ply"))
    surface = str(workdir / "segment" / "surface.ply")
    hybrid = medspring.build(surface, str(workdir / "hybrid.json"), medial=str(workdir / "medial" / "medial.json"))
    alone = medspring.build(surface, str(workdir / "surface_only.json"), surface_only=True)
    return {"info": info, "segment": seg, "medial": med, "hybrid": hybrid, "surface_only": alone,
            "hybrid_path": str(workdir / "hybrid.json"), "surface_path": str(workdir / "surface_only.json")}
