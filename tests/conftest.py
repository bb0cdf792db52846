"""Shared pytest fixtures.

``vicos_tree``: a tiny dataset with the real ViCoS Towel Dataset's names and nesting
(2 backgrounds x 2 cloths x 4 images, per-background annotations.json, depth in mm with
inf/NaN/negative/huge readings); returns a :class:`fixtures.vicos_tree.VicosTree` whose
``root`` is the dataset folder and ``points`` the expected labels per key.
``vicos_tree_root_annotations``: the same tree with one root annotations.json instead.
For other variants call ``fixtures.vicos_tree.build_vicos_tree(tmp_path, ...)``.
"""

from __future__ import annotations

import contextlib
import os
import sys
from pathlib import Path

import pytest

# Headless rendering and no model-hub access, whichever way pytest is started. These must
# be set before mujoco or timm is first imported.
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])
os.environ.setdefault("HF_HUB_OFFLINE", "1")
# Under pytest-xdist (`make test` runs one worker per core) each worker computes on one
# thread: two workers of two OpenMP threads each on two cores wait on each other's spins.
if "PYTEST_XDIST_WORKER" in os.environ:
    os.environ.setdefault("OMP_NUM_THREADS", "1")

# Triton (pulled in by torch._dynamo, e.g. via torchvision.ops) segfaults when its bundled
# LLVM loads after Mesa's EGL driver has made a GL context current; loading it first is
# safe. Only a process that renders and then trains hits this, which the test session does.
with contextlib.suppress(ImportError):  # torch is optional for the simgen and evaluation tests
    import torch._dynamo  # noqa: F401

# Make ``fixtures`` importable from any test under any --import-mode (prepend mode does
# this by itself; importlib mode does not).
if str(Path(__file__).resolve().parent) not in sys.path:
    sys.path.insert(0, str(Path(__file__).resolve().parent))

from fixtures.vicos_tree import VicosTree, build_vicos_tree  # noqa: E402


@pytest.fixture
def vicos_tree(tmp_path) -> VicosTree:
    return build_vicos_tree(tmp_path / "vicos")


@pytest.fixture
def vicos_tree_root_annotations(tmp_path) -> VicosTree:
    return build_vicos_tree(tmp_path / "vicos_root", annotations="root")


@pytest.fixture(scope="session")
def standin_tree(tmp_path_factory):
    """A tiny ViCoS-layout stand-in from simgen.vicos_standin (fixtures/standin.py), made once."""
    from fixtures.standin import make_standin

    return make_standin(tmp_path_factory.mktemp("standin") / "vicos_standin")
