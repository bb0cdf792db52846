"""Views per configuration: one simulation, several renders, each a pure function of (seed, index)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from simgen.config import ConfigError
from simgen.render import gl_available
from simgen.runner import configuration_groups, shard_indices
from simgen.sampler import TowelSampler

GL_OK, GL_REASON = gl_available()

# a small frame and a cheap recipe mix keep these quick; the views code path is the default's
QUICK = dict(towel={"side_range_m": [0.24, 0.27]}, crumple={"mode_weights": {"drop": 1.0, "fold": 1.0}},
             scene={"clutter": {"probability": 1.0, "count_range": [1, 1]}}, camera={"short_side": 128})


def _accepted(sampler: TowelSampler, index: int, seed: int = 5):
    for attempt in range(6):
        out = sampler.generate(seed=seed, index=index, attempt=attempt)
        if out.accepted:
            return out
    raise AssertionError(f"no accepted attempt of sample {index} in 6")


def test_views_per_configuration_must_be_a_positive_integer():
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ConfigError, match="views_per_configuration"):
            TowelSampler(views_per_configuration=bad)


def test_shards_and_worker_tasks_keep_the_views_of_a_configuration_together():
    parts = [shard_indices(1, 13, k, 2, views_per_configuration=3) for k in range(2)]
    assert sorted(parts[0] + parts[1]) == list(range(1, 14))
    for k, part in enumerate(parts):
        assert all((i // 3) % 2 == k for i in part)
    assert parts[0] == [1, 2, 6, 7, 8, 12, 13]
    assert configuration_groups(parts[0], 3) == [[1, 2], [6, 7, 8], [12, 13]]
    assert configuration_groups([0, 1, 2], 1) == [[0], [1], [2]]
    assert shard_indices(0, 7, 1, 3) == [1, 4]   # one view per configuration: i % num_shards as before


@pytest.mark.slow
@pytest.mark.gl
@pytest.mark.skipif(not GL_OK, reason=GL_REASON or "no GL")
def test_views_share_the_towel_and_nothing_that_is_only_seen():
    with TowelSampler(views_per_configuration=2, **QUICK) as sampler:
        first, second = _accepted(sampler, 0), _accepted(sampler, 1)
    a, b = first.meta, second.meta
    assert a["views"] == dict(configuration_index=0, view=0, per_configuration=2)
    assert b["views"] == dict(configuration_index=0, view=1, per_configuration=2) and b["index"] == 1
    # the same simulated towel: its corners are where they were, its class and recipe the same
    np.testing.assert_allclose([c["position_m"] for c in a["corners"]], [c["position_m"] for c in b["corners"]])
    assert a["crumple"] == b["crumple"] and a["towel"] == b["towel"] and a["clutter"] == b["clutter"]
    assert a["configuration"]["class"] == b["configuration"]["class"]
    # what the camera sees is drawn anew
    assert a["camera"]["pose"] != b["camera"]["pose"] and a["lights"] != b["lights"]
    assert a["textures"]["table_repeat_m"] != b["textures"]["table_repeat_m"]
    # the second view reused the simulation: it cost no physics
    assert second.timing["simulate"] == 0.0 and first.timing["simulate"] > 0.0


@pytest.mark.slow
@pytest.mark.gl
@pytest.mark.skipif(not GL_OK, reason=GL_REASON or "no GL")
def test_a_view_is_the_same_whether_or_not_its_configuration_was_cached():
    with TowelSampler(views_per_configuration=2, **QUICK) as sampler:
        _accepted(sampler, 2)
        cached = _accepted(sampler, 3)
    with TowelSampler(views_per_configuration=2, **QUICK) as sampler:
        fresh = _accepted(sampler, 3)
    for name in ("rgb", "depth_m", "instance_mask", "points"):
        np.testing.assert_array_equal(getattr(cached, name), getattr(fresh, name), err_msg=name)
    assert json.dumps(cached.meta, sort_keys=True) == json.dumps(fresh.meta, sort_keys=True)
    # view 0 of configuration 1 is the sample that one view per configuration makes for index 1
    with TowelSampler(views_per_configuration=1, **QUICK) as sampler:
        single = _accepted(sampler, 1)
    with TowelSampler(views_per_configuration=2, **QUICK) as sampler:
        view0 = _accepted(sampler, 2)
    np.testing.assert_array_equal(single.rgb, view0.rgb)
