"""Env options and actions a careless user can give: each refused at gym.make (or at the
call) with an error naming the value, before any scene is built."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gpat_env.sim.env_config import EnvConfig


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"grasp_assist": "false"}, r"grasp_assist='false': expected True or False"),
        ({"non_exact": "no"}, r"non_exact='no': expected True or False"),
        ({"shadows": 1}, r"shadows=1: expected True or False"),
        ({"cd_weight": float("nan")}, r"cd_weight=nan: expected a finite number"),
        ({"settle_time": float("inf")}, r"settle_time=inf: expected a finite number"),
        ({"control_dt": "0.04"}, r"control_dt='0.04': expected a finite number"),
        ({"max_parts": "20"}, r"max_parts='20': expected a whole number"),
        ({"max_steps": 10.0}, r"max_steps=10.0: expected a whole number"),
        ({"width": True}, r"width=True: expected a whole number"),
        ({"data_dir": 123}, r"data_dir=123: expected a directory path or None"),
        ({"robot": None}, r"robot=None: expected a name"),
        ({"matching": "max"}, r"matching='max': expected one of paper, accurate_first"),
        ({"data_dir": "d", "categories": ("chair",)}, r"categories with data_dir='d': the gen"),
        ({"data_dir": "d", "non_exact": True, "split": "val"},
         r"split, non_exact with data_dir='d'"),
    ],
)  # fmt: skip
def test_bad_options_are_refused_by_name(options, message):
    with pytest.raises(ValueError, match=message):
        EnvConfig.from_options(options)


def test_good_options_pass_as_numpy_values():
    config = EnvConfig(max_parts=np.int64(12), num_parts=(2, 12), non_exact=np.bool_(True),
                       cd_weight=np.float32(2))
    assert config.max_parts == 12 and config.non_exact


@settings(max_examples=25, deadline=None, derandomize=True)
@given(st.sampled_from(["cd_weight", "settle_time", "max_rotation", "max_translation"]),
       st.one_of(st.just(float("nan")), st.just(float("inf")), st.just(-float("inf")),
                 st.text(max_size=3), st.none(), st.booleans()))  # fmt: skip
def test_real_options_take_finite_numbers_only(name, value):
    with pytest.raises(ValueError, match=f"^{name}="):
        EnvConfig(**{name: value})


def test_reset_and_part_actions_are_checked():
    import gymnasium as gym

    env = gym.make("GPATAssembly-v0", control_mode="part", num_parts=(2, 3), target_points=500,
                   part_points=100, max_parts=4)  # fmt: skip
    with pytest.raises(ValueError, match=r"reset option sample='x': expected a gpat_env"):
        env.reset(seed=0, options={"sample": "x"})
    env.reset(seed=0)
    pose = np.array([0.0, 0, 0, 1, 0, 0, 0])
    for bad in (1.7, "1", np.array([1, 2])):
        with pytest.raises(ValueError, match=r"action\['part'\] must be a whole number"):
            env.step({"part": bad, "pose": pose})
    with pytest.raises(ValueError, match=r"action\['part'\] must be in \[0, 4\), got 9"):
        env.step({"part": np.int64(9), "pose": pose})
    env.close()
