"""The shared generation step trusts its done-marker only under the generator and configs
that wrote it: a marker from another simgen version makes simgen run again, which resumes
(nothing to redo) or refuses a folder of samples it would not make."""

from __future__ import annotations

import json
import subprocess

import pytest

from pipeline.stages import DONE_MARKER, generate, generator_identity

pytestmark = [pytest.mark.slow, pytest.mark.gl]

TINY = ["camera.width=48", "camera.height=48", "camera.fx=58", "camera.fy=58", "preset=fast", "crumple=flat",
        "scene=table_only", "views_per_configuration=1", "progress=false"]


def test_marker_is_trusted_only_under_the_generator_that_wrote_it(tmp_path):
    pytest.importorskip("mujoco")
    out = tmp_path / "set"
    try:
        generate(out, n=1, seed=3, workers=1, overrides=TINY, capture_errors=True)
    except subprocess.CalledProcessError as err:
        if "EGL" in (err.stderr or "") or "OpenGL" in (err.stderr or ""):
            pytest.skip("no off-screen rendering here")
        raise
    marker = out / DONE_MARKER
    recorded = json.loads(marker.read_text())
    assert {k: recorded[k] for k in generator_identity()} == generator_identity()
    rgb = sorted(out.rglob("*.png"))
    stamps = [p.stat().st_mtime_ns for p in rgb]

    # same request, same generator: skipped without running simgen
    _, seconds = generate(out, n=1, seed=3, workers=1, overrides=TINY)
    assert seconds == recorded["wall_seconds"]

    # a marker from another generator version: simgen runs, resumes (with workers, once
    # crashing on a pool of no processes), and rewrites the marker
    marker.write_text(json.dumps({**recorded, "generator_version": "simgen-0.0.1", "wall_seconds": -1.0}))
    _, seconds = generate(out, n=1, seed=3, workers=2, overrides=TINY)  # 2 workers, nothing left to do
    assert seconds >= 0.0 and json.loads(marker.read_text())["generator_version"] == generator_identity()[
        "generator_version"]
    assert [p.stat().st_mtime_ns for p in rgb] == stamps  # finished samples were kept, not redone

    # a folder whose samples another simgen version made: refused, with a message naming it
    manifest = out / "manifest.json"
    manifest.write_text(json.dumps({**json.loads(manifest.read_text()), "generator_version": "simgen-0.0.1"}))
    marker.unlink()
    with pytest.raises(subprocess.CalledProcessError) as refused:
        generate(out, n=1, seed=3, workers=1, overrides=TINY, capture_errors=True)
    assert "simgen-0.0.1" in refused.value.stderr
