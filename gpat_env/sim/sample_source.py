"""Where the environment's assemblies come from: the generator, or a directory of sample files."""

from __future__ import annotations

import numpy as np

from gpat_env.data.categories import generate_object, split_seed
from gpat_env.data.dataset import SampleSpec, make_sample, sample_files
from gpat_env.data.prepare import SampleConfig, Scenario
from gpat_env.data.sample import AssemblySample, load_sample
from gpat_env.sim.env_config import EnvConfig

MAX_DRAWS = 400


class SampleSource:
    """Draws an :class:`AssemblySample` per episode from the config's source."""

    def __init__(self, config: EnvConfig) -> None:
        self.config = config
        self.files = sample_files(config.data_dir) if config.data_dir else None
        self.sample_config = SampleConfig(
            target_points=config.target_points,
            part_points=config.part_points,
            part_dense=max(SampleConfig.part_dense, config.part_points),
        )

    def draw(self, rng: np.random.Generator) -> AssemblySample:
        """A sample whose part count lies in ``config.num_parts`` (bounded number of draws).

        For the generator the part count is checked on the object, before the costly sampling.
        """
        low, high = self.config.num_parts
        counts = []
        for _ in range(MAX_DRAWS):
            sample = self._one(rng)
            if low <= sample.num_parts <= high:
                return sample
            counts.append(sample.num_parts)
        raise RuntimeError(
            f"no sample with {low}..{high} parts in {MAX_DRAWS} draws from "
            f"{self.config.data_dir or self.config.categories} (drew part counts "
            f"{sorted(set(counts))})"
        )

    def _one(self, rng: np.random.Generator) -> AssemblySample | _PartCount:
        if self.files is not None:
            return load_sample(self.files[int(rng.integers(len(self.files)))])
        category = self.config.categories[int(rng.integers(len(self.config.categories)))]
        instance = int(rng.integers(1_000_000))
        low, high = self.config.num_parts
        count = len(generate_object(category, split_seed(self.config.split, instance)).parts)
        if not low <= count <= high:
            return _PartCount(count)
        scenario = Scenario(random_pose=self.config.random_pose, non_exact=self.config.non_exact)
        scan = self.config.scan if self.config.target == "scan" else None
        spec = SampleSpec(category, self.config.split, instance, scenario, self.sample_config,
                          scan)  # fmt: skip
        return make_sample(spec)


class _PartCount:
    """Stands in for a sample whose object was rejected on its part count alone."""

    def __init__(self, num_parts: int) -> None:
        self.num_parts = num_parts
