"""Task names parsed once (suite/tasks/ids.py): every registered reaching task has a
TaskId whose parts are its spec's, and the modules that needed a part of a name agree."""

from __future__ import annotations

import pytest

from suite.errors import ReachError
from suite.report.plots import family_of
from suite.tasks import TASKS, get_spec
from suite.tasks.ids import NAMES, PUBLISHED_NAMES, member_name, task_id
from suite.tasks.instances import FAMILY, PUBLISHED


def test_every_registered_task_parses_into_its_specs_parts():
    assert set(NAMES) == set(TASKS) and PUBLISHED_NAMES == tuple(PUBLISHED)
    for name in TASKS:
        tid, spec = task_id(name), get_spec(name)
        assert (tid.links, tid.basis) == (spec.links, spec.basis), name
        assert tid.dim == spec.links * spec.basis
        assert member_name(tid.published, tid.links, tid.basis) == name
        assert tid.noisy == (spec.action_noise_std > 0)
        assert (name in FAMILY) == (not tid.published_size)


def test_by_hand():
    tid = task_id("viapoint-noisy-20x10")
    assert (tid.published, tid.base, tid.links, tid.basis, tid.dim, tid.noisy) == (
        "viapoint-noisy", "viapoint", 20, 10, 200, True)
    assert task_id("hole") == task_id("hole")  # parsed once
    assert family_of("hole-20x5") == "hole" and family_of("viapoint-noisy-10x5") == (
        "viapoint-noisy")
    assert family_of("rosenbrock-15-noisy") == "rosenbrock-noisy"
    with pytest.raises(ReachError, match="unknown task 'hole-3x5'; did you mean"):
        task_id("hole-3x5")


def test_the_families_table_gives_the_published_names_and_their_parts():
    """One row per published task (suite/tasks/families.py): its name, its noisy variant's
    ``<name>-noisy``, its draw and its demonstration are what the suite uses."""
    import numpy as np

    from suite.tasks import hole, viapoint
    from suite.tasks.demonstrations import hole_demonstration
    from suite.tasks.families import FAMILIES, NOISY_SUFFIX

    assert list(FAMILIES) == ["viapoint", "hole"]
    assert PUBLISHED_NAMES == ("viapoint", "viapoint-noisy", "hole")
    for name, family in FAMILIES.items():
        if family.noisy is not None:
            assert family.noisy(family.published).name == name + NOISY_SUFFIX
        drawn = family.draw(np.random.default_rng(2), 2)
        assert (drawn.name, drawn.instance) == (name, 2)
    assert FAMILIES["viapoint"].draw is viapoint.draw and FAMILIES["hole"].draw is hole.draw
    assert FAMILIES["hole"].demonstration is hole_demonstration
    assert FAMILIES["viapoint"].demonstration is None  # starts from rest
    assert task_id("hole-10x5").base == "hole" and task_id("viapoint-noisy").base == "viapoint"
