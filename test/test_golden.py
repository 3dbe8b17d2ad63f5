"""The six built-ins plan exactly as committed in ``test/golden/builtins.json``.

A restructuring must leave every plan bit-identical; a change that alters the physics or the
search regenerates the file (``python -m test.golden.plans --write``) in a commit that says
why.
"""

import json

import pytest

from test.golden.plans import GOLDEN_FILE, plan_record

GOLDEN = json.loads(GOLDEN_FILE.read_text())


@pytest.mark.timeout(1800)
@pytest.mark.parametrize('name', sorted(GOLDEN))
def test_builtin_plan_is_bit_identical(name):
    assert plan_record(name) == GOLDEN[name]


def test_every_builtin_has_a_golden_record():
    from rover_kinoplan.scenario import builtin_names
    assert sorted(builtin_names()) == sorted(GOLDEN)
