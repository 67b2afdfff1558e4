from pathlib import Path

import pytest

from euroc_description.description import TaskDescription

FIXTURES = Path(__file__).parent / "fixtures"
FIXTURE_NAMES = ("task1_like", "task5_like", "task6_like")


def load_fixture(name: str) -> TaskDescription:
    path = FIXTURES / f"{name}.yml"
    return TaskDescription.from_yaml(path.read_text(), str(path))


@pytest.fixture(params=FIXTURE_NAMES)
def any_description(request) -> TaskDescription:
    return load_fixture(request.param)


@pytest.fixture
def task1() -> TaskDescription:
    return load_fixture("task1_like")


@pytest.fixture
def task5() -> TaskDescription:
    return load_fixture("task5_like")
