"""Shared fixtures: small samples so the suite stays fast on two cores."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering, before anything imports MuJoCo

import numpy as np
import pytest
from hypothesis import settings

from gpat_env.data.dataset import SampleSpec, make_sample
from gpat_env.data.prepare import SampleConfig, Scenario

# the same examples on every run and machine (a failure reproduces); each test's own
# @settings (max_examples, deadline) still override the profile's defaults
settings.register_profile("ci", derandomize=True)
settings.load_profile("ci")

SMALL = SampleConfig(target_points=1000, part_points=200, dense_factor=5, part_dense=600)


@pytest.fixture(scope="session")
def small_config() -> SampleConfig:
    return SMALL


@pytest.fixture(scope="session")
def chair_sample():
    return make_sample(SampleSpec("chair", "test", 1, Scenario(), SMALL))


@pytest.fixture(scope="session")
def random_chair_sample():
    return make_sample(SampleSpec("chair", "test", 1, Scenario(random_pose=True), SMALL))


@pytest.fixture()
def rng() -> np.random.Generator:
    return np.random.default_rng(0)
