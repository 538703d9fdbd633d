"""Deterministic sample generation: (category, split, instance, scenario) -> AssemblySample.

Instance ``i`` of a split is the object of seed :func:`gpat_env.data.categories.split_seed`. The
sample's own randomness (surface sampling, target rotation) comes from a generator keyed by
(object seed, category, scenario, attempt). A non-exact sample whose primitive assembly is
rejected (see :mod:`gpat_env.data.prepare`) is regenerated from the next object of the same split
(instance ``i + 1_000_003 * attempt``), at most :data:`MAX_ATTEMPTS` times.
"""

from __future__ import annotations

import json
import zlib
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from gpat_env.data.categories import check_split, generate_object, split_seed
from gpat_env.data.prepare import RejectedSample, SampleConfig, Scenario, prepare_sample
from gpat_env.data.sample import AssemblySample, SampleFormatError, load_sample
from gpat_env.data.scan import ScanConfig

MAX_ATTEMPTS = 20
_RETRY_STRIDE = 1_000_003


@dataclass(frozen=True)
class SampleSpec:
    """Everything that determines one sample."""

    category: str
    split: str
    instance: int
    scenario: Scenario = Scenario()
    config: SampleConfig = SampleConfig()
    scan: ScanConfig | None = None  # a scanned target (gpat_env.data.scan), not a complete one

    def file_name(self, position: int) -> str:
        kind = "" if self.scan is None else "_scan"
        return (
            f"{position:06d}_{self.category}_{self.split}{self.instance}_{self.scenario.name}"
            f"{kind}.npz"
        )


def make_sample(spec: SampleSpec) -> AssemblySample:
    """Generate the sample of ``spec`` (deterministic on every machine)."""
    check_split(spec.split)
    category_key = zlib.crc32(spec.category.encode())
    for attempt in range(MAX_ATTEMPTS):
        seed = split_seed(spec.split, spec.instance + _RETRY_STRIDE * attempt)
        obj = generate_object(spec.category, seed)
        rng = np.random.default_rng([seed, category_key, int(spec.scenario.non_exact)])
        pose_rng = np.random.default_rng([seed, category_key, 2])
        scan_rng = np.random.default_rng([seed, category_key, 3])  # the scan's sensor noise
        try:
            return prepare_sample(obj, spec.scenario, rng, spec.config, pose_rng, spec.scan,
                                  scan_rng)  # fmt: skip
        except RejectedSample:
            continue
    raise RuntimeError(
        f"{spec.category} {spec.split} instance {spec.instance}: every one of {MAX_ATTEMPTS} "
        f"objects was rejected for scenario {spec.scenario.name}"
    )


def dataset_specs(
    split: str,
    categories: tuple[str, ...],
    num: int,
    seed: int = 0,
    scenario: Scenario = Scenario(),
    config: SampleConfig = SampleConfig(),
    scan: ScanConfig | None = None,
) -> list[SampleSpec]:
    """``num`` specs cycling through ``categories``; instances ``seed, seed + 1, ...`` of each
    (scanned targets with ``scan``)."""
    if num < 1:
        raise ValueError(f"num must be >= 1, got {num}")
    if not categories:
        raise ValueError("categories is empty; expected at least one category name")
    if seed < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    return [
        SampleSpec(
            categories[j % len(categories)],
            split,
            seed + j // len(categories),
            scenario,
            config,
            scan,
        )
        for j in range(num)
    ]


def _write(args: tuple[SampleSpec, Path]) -> dict:
    spec, path = args
    sample = None
    if path.exists():
        try:
            sample = load_sample(path)  # resume: keep files that are already complete
        except SampleFormatError:
            sample = None
    counts = (spec.config.target_points, spec.config.part_points)
    if sample is not None and (len(sample.target_points), sample.part_points.shape[1]) != counts:
        raise ValueError(
            f"{path} holds {len(sample.target_points)} target and {sample.part_points.shape[1]} "
            f"part points, not the {counts[0]} and {counts[1]} asked for: use another out_dir"
        )
    wanted = (None, None) if spec.scan is None else ("scan", spec.scan.to_dict())
    if sample is not None and (sample.target_kind, sample.scan_config) != (
        wanted[0] or "complete", wanted[1]
    ):
        raise ValueError(
            f"{path} holds a {sample.target_kind} target made otherwise than asked "
            f"({sample.scan_config} against {wanted[1]}): use another out_dir"
        )
    if sample is None:
        sample = make_sample(spec)
        tmp = path.with_name(path.stem + ".part.npz")
        sample.save(tmp)
        tmp.replace(path)
    return {
        "file": path.name,
        "category": spec.category,
        "split": spec.split,
        "instance": spec.instance,
        "scenario": spec.scenario.name,
        "target": sample.target_kind,
        "variant": sample.variant,
        "num_parts": sample.num_parts,
    }


def generate_dataset(
    specs: list[SampleSpec], out_dir: str | Path, workers: int = 1, progress: bool = True
) -> Path:
    """Write one file per spec and an ``index.json``; files already complete are kept."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers={workers!r}: expected an integer >= 1")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    jobs = [(spec, out / spec.file_name(j)) for j, spec in enumerate(specs)]
    bar = tqdm(total=len(jobs), desc="samples", unit="sample", disable=not progress)
    if workers > 1:
        with ProcessPoolExecutor(workers) as pool:
            entries = []
            for entry in pool.map(_write, jobs, chunksize=4):
                entries.append(entry)
                bar.update()
    else:
        entries = []
        for job in jobs:
            entries.append(_write(job))
            bar.update()
    bar.close()
    index = out / "index.json"
    index.write_text(json.dumps({"format_version": 1, "samples": entries}, indent=1))
    return index


def sample_files(data_dir: str | Path) -> list[Path]:
    """The sample files of a directory, in index order when it has an index.json."""
    data_dir = Path(data_dir)
    if not data_dir.is_dir():
        raise FileNotFoundError(f"{data_dir} is not a directory")
    index = data_dir / "index.json"
    if index.exists():
        try:
            entries = json.loads(index.read_text())["samples"]
            return [data_dir / entry["file"] for entry in entries]
        except (json.JSONDecodeError, KeyError, TypeError) as error:
            raise ValueError(
                f"{index} is not a sample index ({type(error).__name__}: {error}); expected "
                f'{{"samples": [{{"file": ...}}, ...]}} as gpat dataset generate writes it, or '
                f"delete it to read every .npz of the directory"
            ) from error
    files = sorted(p for p in data_dir.glob("*.npz") if not p.name.endswith(".part.npz"))
    if not files:
        raise FileNotFoundError(f"{data_dir} holds no .npz sample files")
    return files
