"""The planning benchmark: planners side by side on the paper's 8 scenarios.

A scenario is ``{unseen_instance,unseen_category}_{canonical,random}_{exact,nonexact}``:
unseen instance = the test split of the training categories, unseen category = the test split
of the held-out categories. Sample ``j`` of a scenario cycles through its categories (instance
``seed + j // C``), so every planner sees the same samples. With a data directory, the single
scenario ``data`` holds its files.

Per-sample records go to ``samples.jsonl`` as they finish, keyed by planner, planner options
and sample; a rerun into the same output directory skips the records already there, so an
interrupted run resumes (a last record cut short by the interruption is dropped, with a
warning) and planners (or other options) can be added to a finished table. An output directory
holding records for other samples (scenarios, number, seed, data) is refused; one without
records is taken over. Every option is checked before anything is written. Results are
deterministic for a given seed whatever the worker count: a job depends only on its sample.

Plans are scored with ``matching`` (:data:`gpat_env.data.metrics.MATCHINGS`; the paper's by
default),
a setting of the samples' directory: records scored another way are refused, never mixed.

With ``execute``, each plan is also carried out by the robot in ``GPATAssembly-v0``
(:func:`gpat_env.sim.execute.execute_sample`, with ``execute_options`` as env options; ``gpat
bench --execute``); records then get an ``executed`` block and the results an ``executed``
block next to each planning block. The simulator is imported only by a run that executes.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from gpat_env.data.categories import HELD_OUT_CATEGORIES, TRAIN_CATEGORIES
from gpat_env.data.dataset import SampleSpec, dataset_specs, make_sample, sample_files
from gpat_env.data.metrics import check_matching
from gpat_env.data.prepare import Scenario
from gpat_env.data.records import keep_records, read_records
from gpat_env.data.sample import load_sample
from gpat_env.data.scan import ScanConfig
from planner.plan import check_count
from planner.registry import check_planner_options, load_planner
from planner.scoring import evaluate_plan

SCENARIOS: tuple[str, ...] = tuple(
    f"{group}_{pose}_{parts}"
    for group in ("unseen_instance", "unseen_category")
    for pose in ("canonical", "random")
    for parts in ("exact", "nonexact")
)
DATA_SCENARIO = "data"
PAPER_PAIR = ("table", "display")  # the paper's own unseen categories, of the held-out four


def parse_scenarios(text: str) -> tuple[str, ...]:
    """'all' or a comma-separated list of scenario names."""
    if text == "all":
        return SCENARIOS
    return check_scenarios(tuple(n.strip() for n in text.split(",")))


def _check_names(names: tuple[str, ...], field_name: str, what: str) -> None:
    """Refuse a plain string (a tuple of its letters), no names or a name given twice."""
    if isinstance(names, str):
        raise ValueError(f"{field_name}={names!r}: expected a tuple of {what}, e.g. ({names!r},)")
    if not names:
        raise ValueError(f"{field_name}=(): expected at least one {what[:-1]}")
    twice = sorted({n for n in names if list(names).count(n) > 1})
    if twice:
        raise ValueError(f"{field_name}={tuple(names)!r} names {', '.join(twice)} more than once")


def check_scenarios(names: tuple[str, ...]) -> tuple[str, ...]:
    """``names`` if they are distinct scenario names; a ValueError naming the bad one."""
    _check_names(names, "scenarios", "scenario names")
    for name in names:
        if name not in SCENARIOS:
            raise ValueError(
                f"unknown scenario {name!r}; expected 'all' or some of {', '.join(SCENARIOS)}"
            )
    return tuple(names)


def scenario_specs(
    scenario: str, num: int, seed: int, scan: ScanConfig | None = None
) -> list[SampleSpec]:
    """The samples of a benchmark scenario (their targets scanned with ``scan``: the same
    objects, parts and ground truth as the complete targets')."""
    group, pose, parts = scenario.rsplit("_", 2)
    categories = TRAIN_CATEGORIES if group == "unseen_instance" else HELD_OUT_CATEGORIES
    return dataset_specs(
        "test", categories, num, seed, Scenario(pose == "random", parts == "nonexact"),
        scan=scan,
    )  # fmt: skip


@dataclass(frozen=True)
class BenchmarkConfig:
    planners: tuple[str, ...]
    scenarios: tuple[str, ...] = SCENARIOS
    num: int = 100
    seed: int = 0
    data_dir: str | None = None
    planner_options: dict[str, dict[str, Any]] = field(default_factory=dict)
    execute: bool = False  # also carry out each plan with the robot (gpat_env.sim.execute)
    execute_options: dict[str, Any] = field(default_factory=dict)
    matching: str = "paper"  # gpat_env.data.metrics.MATCHINGS
    scan: ScanConfig | None = None  # scanned targets of the scenarios' samples (gpat_env.data.scan)
    hidden_parts: bool = True  # on scans: unused parts placed where no camera saw (hidden.py)
    scan_fit: bool = True  # on scans: poses refit to what the cameras saw (planner/scan_fit.py)

    def __post_init__(self) -> None:
        """Every option checked here, before a sample is made or a file written (the planner
        names and options by :func:`run_benchmark`, which imports the planners)."""
        _check_names(self.planners, "planners", "planner names")
        check_matching(self.matching)
        if "matching" in self.execute_options:
            raise ValueError(
                f"execute_options={self.execute_options!r}: the executor scores with the "
                f"benchmark's matching; set BenchmarkConfig.matching instead"
            )
        check_scenarios(self.scenarios)
        check_count(self.num, "num", 1)
        check_count(self.seed, "seed", 0, " (the first instance index)")
        if self.scan is not None and not isinstance(self.scan, ScanConfig):
            raise ValueError(f"scan={self.scan!r}: expected a gpat_env.data.scan.ScanConfig")
        if self.scan is not None and self.data_dir is not None:
            raise ValueError(
                f"scan with data_dir={self.data_dir!r}: a data directory's targets are as its "
                f"files hold them (gpat dataset generate --target scan writes scanned ones)"
            )
        if self.data_dir is not None and tuple(self.scenarios) != SCENARIOS:
            raise ValueError(
                f"scenarios={tuple(self.scenarios)!r} with data_dir={self.data_dir!r}: a data "
                f"directory is one scenario of its own ('data'); drop the scenarios"
            )
        if not isinstance(self.execute, bool):
            raise ValueError(f"execute={self.execute!r}: expected True or False")
        if self.execute_options and not self.execute:
            raise ValueError(
                f"execute_options={self.execute_options!r} without execute: they would be "
                f"ignored; expected execute=True with them"
            )


@dataclass(frozen=True)
class _Job:
    scenario: str
    index: int
    source: SampleSpec | str  # a spec to generate, or a file to load
    planners: tuple[str, ...]
    planner_options: dict[str, dict[str, Any]]
    execute: bool = False
    execute_options: dict[str, Any] = field(default_factory=dict)
    matching: str = "paper"
    sample_id: str | None = None  # a file's content hash; None for a generated sample
    hidden_parts: bool = True
    scan_fit: bool = True


def sample_file_id(path: str | Path) -> str:
    """The content hash of a sample file (SHA-256, 16 hex digits): a record made for it
    serves only while the file holds the same bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def weights_identity(name: str, options: dict[str, Any]) -> str | None:
    """The file name and content hash of the weights planner ``name`` plans with under
    ``options`` (None for a planner without weights)."""
    info = getattr(_planner(name, options), "weights_info", None)
    if info is None or info.get("checkpoint") is None:
        return None
    from planner.gpat.planner import WEIGHTS  # where the shipped files are

    path = Path(info["checkpoint"])
    path = path if path.is_file() else WEIGHTS / path
    return f"{path.name}:{sample_file_id(path)}"


EXECUTOR = "gpat_env.sim.execute:execute_sample"  # who carried out a record's plan


_PLANNERS: dict[tuple[str, str], Any] = {}


def _planner(name: str, options: dict[str, Any]) -> Any:
    key = (name, json.dumps(options, sort_keys=True))
    if key not in _PLANNERS:
        _PLANNERS[key] = load_planner(name, **options)
    return _PLANNERS[key]


def _run_job(job: _Job) -> list[dict[str, Any]]:
    sample = (
        make_sample(job.source) if isinstance(job.source, SampleSpec) else load_sample(job.source)
    )
    records = []
    for name in job.planners:
        planner = _planner(name, job.planner_options.get(name, {}))
        record, plan = evaluate_plan(planner, sample, job.matching, job.hidden_parts, job.scan_fit)
        if job.execute:
            from gpat_env.sim.execute import execute_sample  # MuJoCo only when executing

            record["executed"] = execute_sample(sample, plan, matching=job.matching,
                                                **job.execute_options)  # fmt: skip
        record.update(
            planner=name, scenario=job.scenario, index=job.index, category=sample.category
        )
        if job.sample_id is not None:
            record["sample"] = job.sample_id
        records.append(record)
    return records


def _jobs(config: BenchmarkConfig) -> list[_Job]:
    jobs = []
    if config.data_dir is not None:
        files = sample_files(config.data_dir)
        missing = [path for path in files if not Path(path).is_file()]
        if missing:
            raise FileNotFoundError(
                f"{config.data_dir} lists {len(missing)} sample file(s) it does not hold, e.g. "
                f"{missing[0]}"
            )
        for j, path in enumerate(files):
            parts = load_sample(path).num_parts  # validated whole before any planning
            if parts < 2:
                raise ValueError(
                    f"{path}: {parts} part; the benchmark needs at least 2 (with one, every "
                    f"segmentation is right)"
                )
            jobs.append(_Job(DATA_SCENARIO, j, str(path), config.planners, config.planner_options,
                             config.execute, config.execute_options,
                             config.matching, sample_file_id(path),
                             config.hidden_parts, config.scan_fit))  # fmt: skip
        return jobs
    for scenario in config.scenarios:
        for j, spec in enumerate(scenario_specs(scenario, config.num, config.seed, config.scan)):
            jobs.append(_Job(scenario, j, spec, config.planners, config.planner_options,
                             config.execute, config.execute_options,
                             config.matching, hidden_parts=config.hidden_parts,
                             scan_fit=config.scan_fit))  # fmt: skip
    return jobs


def aggregate(records: list[dict[str, Any]], planners: tuple[str, ...]) -> dict[str, Any]:
    """The results document: per planner, per scenario, the means (and median time)."""
    out: dict[str, Any] = {"planners": {}}
    for name in planners:
        scenarios: dict[str, Any] = {}
        mine = [r for r in records if r["planner"] == name]
        for scenario in dict.fromkeys(r["scenario"] for r in mine):
            rows = [r for r in mine if r["scenario"] == scenario]
            segs = [r["seg_acc"] for r in rows if r["seg_acc"] is not None]
            scenarios[scenario] = {
                "cd": float(np.mean([r["cd"] for r in rows])),
                "pa": float(np.mean([r["pa"] for r in rows])),
                "sr": float(np.mean([r["success"] for r in rows])),
                "seg_acc": float(np.mean(segs)) if segs else None,
                "plan_ms_median": float(np.median([r["plan_ms"] for r in rows])),
                "n": len(rows),
            }
            pair = [r for r in rows if r["category"] in PAPER_PAIR]
            if scenario.startswith("unseen_category") and pair:
                scenarios[scenario]["paper_pair"] = {
                    "cd": float(np.mean([r["cd"] for r in pair])),
                    "pa": float(np.mean([r["pa"] for r in pair])),
                    "sr": float(np.mean([r["success"] for r in pair])),
                    "n": len(pair),
                }
            executed = [r["executed"] for r in rows if "executed" in r]
            if executed:
                scenarios[scenario]["executed"] = {
                    "cd": float(np.mean([e["cd"] for e in executed])),
                    "pa": float(np.mean([e["pa"] for e in executed])),
                    "sr": float(np.mean([e["success"] for e in executed])),
                    "n": len(executed),
                }
        out["planners"][name] = {"scenarios": scenarios, "categories": _per_category(mine)}
    return out


def _per_category(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Means per object category over every scenario (where the unseen categories fail)."""
    categories: dict[str, Any] = {}
    for category in sorted(dict.fromkeys(r["category"] for r in rows)):
        mine = [r for r in rows if r["category"] == category]
        segs = [r["seg_acc"] for r in mine if r["seg_acc"] is not None]
        categories[category] = {
            "pa": float(np.mean([r["pa"] for r in mine])),
            "sr": float(np.mean([r["success"] for r in mine])),
            "seg_acc": float(np.mean(segs)) if segs else None,
            "parts": float(np.mean([r["num_parts"] for r in mine])),
            "n": len(mine),
        }
    return categories


def _short(scenario: str) -> str:
    if scenario == DATA_SCENARIO:
        return "data"
    group, pose, parts = scenario.rsplit("_", 2)
    return f"{'UI' if group == 'unseen_instance' else 'UC'} {pose[:3]} {parts}"


def _percent(value: float | None) -> str:
    return "-" if value is None else f"{value * 100:.1f}"


def _metrics_cell(r: dict[str, Any] | None) -> str | None:
    """CD x 1000 / PA % / SR % of a result cell."""
    return (
        None if r is None else f"{r['cd'] * 1000:.1f} / {_percent(r['pa'])} / {_percent(r['sr'])}"
    )


def _rows(
    planners: dict[str, Any], columns: list[str], cell: Callable[[dict[str, Any], str], str | None]
) -> list[str]:
    """One markdown row per planner; ``cell(block, column)`` is a cell's text, None for '-'."""
    return [
        f"| {name} | " + " | ".join(cell(block, c) or "-" for c in columns) + " |"
        for name, block in planners.items()
    ]


def format_table(results: dict[str, Any]) -> str:
    """Markdown: the paper's layout (CD x 1000 / PA % / SR %), then seg. accuracy and time,
    the means per category, and the executed metrics when there are any."""
    planners = results["planners"]
    scenarios = list(dict.fromkeys(s for p in planners.values() for s in p["scenarios"]))
    head = "| planner | " + " | ".join(_short(s) for s in scenarios) + " |"
    rule = "|---|" + "---|" * len(scenarios)
    scan = results.get("config", {}).get("scan")
    targets = (f"targets: scans ({scan['views']} views, depth noise {scan['noise']:g} R)"
               if scan else "targets: complete")  # fmt: skip
    if scan:
        hidden = results["config"].get("hidden_parts", False)  # runs from before: left unused
        targets += ("; parts no camera saw placed in the space it could not see into"
                    if hidden else "; parts no camera saw left unused")  # fmt: skip
        fit = results["config"].get("scan_fit", False)  # runs from before: box poses only
        targets += ("; poses fit to what the cameras saw" if fit
                    else "; box poses, not fit to what the cameras saw")  # fmt: skip
    lines = [targets, "", "CD x1000 / PA % / SR %", "", head, rule]
    lines += _rows(planners, scenarios, lambda b, s: _metrics_cell(b["scenarios"].get(s)))

    def timing(block: dict[str, Any], s: str) -> str | None:
        r = block["scenarios"].get(s)
        return None if r is None else f"{_percent(r['seg_acc'])} / {r['plan_ms_median']:.0f}"

    lines += ["", "segmentation accuracy % / median planning ms", "", head, rule]
    lines += _rows(planners, scenarios, timing)
    paired = [s for s in scenarios if any("paper_pair" in p["scenarios"].get(s, {})
                                          for p in planners.values())]  # fmt: skip
    if paired:
        lines += ["", f"unseen categories, the paper's pair ({', '.join(PAPER_PAIR)}) alone: "
                  "CD x1000 / PA % / SR %", "",
                  "| planner | " + " | ".join(_short(s) for s in paired) + " |",
                  "|---|" + "---|" * len(paired)]  # fmt: skip

        def pair(block: dict[str, Any], s: str) -> str | None:
            return _metrics_cell(block["scenarios"].get(s, {}).get("paper_pair"))

        lines += _rows(planners, paired, pair)
    cells = {c: r for p in planners.values() for c, r in p.get("categories", {}).items()}
    if cells:

        def category(block: dict[str, Any], c: str) -> str | None:
            r = block.get("categories", {}).get(c)
            if r is None:
                return None
            return f"{_percent(r['pa'])} / {_percent(r['sr'])} / {_percent(r['seg_acc'])}"

        names = " | ".join(f"{c} ({r['parts']:.1f} parts)" for c, r in cells.items())
        lines += ["", "per category, all scenarios: PA % / SR % / segmentation %", "",
                  f"| planner | {names} |", "|---|" + "---|" * len(cells)]  # fmt: skip
        lines += _rows(planners, list(cells), category)
    weights = {n: p["weights"] for n, p in planners.items() if p.get("weights")}
    if weights:
        lines += ["", "weights: " + "; ".join(
            f"{n} {w['checkpoint']} (trained on {', '.join(w['trained_on'] or ['?'])})"
            for n, w in weights.items())]  # fmt: skip
    if any("executed" in r for p in planners.values() for r in p["scenarios"].values()):
        lines += ["", "executed by the robot: CD x1000 / PA % / SR %", "", head, rule]
        lines += _rows(
            planners,
            scenarios,
            lambda b, s: _metrics_cell(b["scenarios"].get(s, {}).get("executed")),
        )
    return "\n".join(lines)


def run_benchmark(
    config: BenchmarkConfig, out_dir: str | Path, workers: int = 1, progress: bool = True
) -> dict[str, Any]:
    """Evaluate, write ``results.json``, ``results.md`` and ``samples.jsonl``; return results."""
    check_count(workers, "workers", 1)
    # everything that can fail is checked before anything is written: a failed run leaves no
    # settings behind that a later run into the same directory would be refused for
    for name in config.planners:  # refused here, not in a worker after samples were made
        check_planner_options(name, config.planner_options.get(name, {}))
    all_jobs = _jobs(config)  # the sample specs (or files): a bad seed or data directory
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"out_dir={str(out)!r} is a file; expected a directory")
    # records are keyed by planner, its options and the sample; the samples must match to reuse
    # what the samples and their scoring depend on (complete targets, the default, recorded
    # as before scans existed, so that such directories stay valid)
    settings = json.dumps(
        {
            k: v
            for k, v in asdict(config).items()
            if k not in ("planners", "planner_options", "execute", "execute_options")
            and not (k == "scan" and v is None)
            and not (k in ("hidden_parts", "scan_fit") and config.scan is None)  # on scans only
        },
        sort_keys=True,
    )
    settings_file, records_file = out / "settings.json", out / "samples.jsonl"

    weights = {name: weights_identity(name, config.planner_options.get(name, {}))
               for name in config.planners}  # fmt: skip

    def options_of(planner: str) -> str:
        """A record's key of its planner's options, and of its weights where it has some:
        a record made with other weights (another default) is not reused."""
        options = dict(config.planner_options.get(planner, {}))
        if weights[planner] is not None:
            options["weights_file"] = weights[planner]
        return json.dumps(options, sort_keys=True)

    def complete(record: dict[str, Any] | None) -> bool:
        """A record serves this run: present, and executed the same way when executing."""
        if record is None:
            return False
        wanted = {"by": EXECUTOR, **config.execute_options} if config.execute else None
        return wanted is None or record.get("executed_by") == wanted

    Key = tuple[str, str, str, int, str | None]

    def key(planner: str, options: str, scenario: str, index: int, sample: str | None) -> Key:
        return planner, options, scenario, index, sample

    def key_of(r: dict[str, Any]) -> Key:
        return key(r["planner"], r["options"], r["scenario"], r["index"], r.get("sample"))

    done: dict[Key, dict[str, Any]] = {}
    text = records_file.read_text() if records_file.exists() else ""
    if text.strip():  # results to protect: only for the same samples
        if not settings_file.exists() or settings_file.read_text() != settings:
            held = settings_file.read_text() if settings_file.exists() else "no settings.json"
            raise ValueError(
                f"{out} holds results for other samples or another matching ({held}); use "
                f"another --out or delete it"
            )
    records, kept = read_records(records_file)  # a record cut short by a kill dropped
    for r in records:
        done[key_of(r)] = r
    out.mkdir(parents=True, exist_ok=True)
    if not text.strip():  # new, or no results yet: these samples' directory from now on
        settings_file.write_text(settings)
        records_file.write_text("")
    else:
        keep_records(records_file, kept)
    jobs = []
    for job in all_jobs:  # run only the planners a job has no record of yet
        missing = tuple(
            p
            for p in job.planners
            if not complete(
                done.get(key(p, options_of(p), job.scenario, job.index, job.sample_id))
            )
        )
        if missing:
            jobs.append(replace(job, planners=missing))
    with records_file.open("a") as sink, tqdm(total=len(jobs), desc="bench", unit="sample",
                                               disable=not progress) as bar:  # fmt: skip

        def keep(records: list[dict[str, Any]]) -> None:
            for r in records:
                r["options"] = options_of(r["planner"])
                if config.execute:
                    r["executed_by"] = {"by": EXECUTOR, **config.execute_options}
                done[key_of(r)] = r
                sink.write(json.dumps(r) + "\n")
            sink.flush()
            bar.update()

        if workers > 1:
            # spawned, not forked: a fork of a process that has run torch's (or pykdtree's)
            # OpenMP threads hangs at the child's first parallel region, so a benchmark run
            # after planning in the same process would never finish
            spawn = multiprocessing.get_context("spawn")
            with ProcessPoolExecutor(workers, mp_context=spawn) as pool:
                for records in pool.map(_run_job, jobs):
                    keep(records)
        else:
            for job in jobs:
                keep(_run_job(job))
    # the results of this run's samples only: a record of a file since changed or removed,
    # of another planner or options, stays in the log and out of the table
    current = [key(p, options_of(p), job.scenario, job.index, job.sample_id)
               for job in all_jobs for p in config.planners]  # fmt: skip
    ordered = [done[k] for k in current if k in done]
    results = aggregate(ordered, config.planners)
    for name in config.planners:  # which weights a learned planner planned with
        info = getattr(_planner(name, config.planner_options.get(name, {})), "weights_info", None)
        if info is not None:
            results["planners"][name]["weights"] = info
    results["config"] = asdict(config)
    (out / "results.json").write_text(json.dumps(results, indent=1))
    (out / "results.md").write_text(format_table(results) + "\n")
    return results


_MATCHING_NAMES = {"paper": "paper's", "accurate_first": "accurate_first"}


def read_results(directory: str | Path) -> tuple[Path, dict[str, Any]]:
    """The ``results.json`` of a benchmark run in ``directory``, and its path; a
    FileNotFoundError saying how to make it when there is none."""
    path = Path(directory) / "results.json"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no results.json (run gpat bench --out {directory})")
    return path, json.loads(path.read_text())


def results_document(directories: list[Path], title: str = "Results") -> str:
    """Markdown of the benchmark results in ``directories`` (each holding the
    ``results.json`` of a run): per run, its settings and the command's tables, as
    :func:`format_table` writes them. ``gpat results`` writes ``docs/results.md`` with it,
    so that no table of results is typed by hand."""
    parts = [f"# {title}", "",
             "Written by `gpat results` from the benchmark's `results.json` files; rerun it "
             "after a benchmark rather than editing this file.", ""]  # fmt: skip
    for directory in directories:
        _, results = read_results(directory)
        config = results.get("config", {})
        options = {k: v for k, v in config.get("planner_options", {}).items() if v}
        matching = _MATCHING_NAMES[config.get("matching", "accurate_first")]
        settings = [f"planners {', '.join(results['planners'])}",
                    f"{config.get('num')} samples per scenario from seed {config.get('seed')}",
                    f"the {matching} matching"]  # fmt: skip
        if options:
            settings.append(f"options {json.dumps(options, sort_keys=True)}")
        parts += [f"## {Path(directory).name}", "", "; ".join(settings) + ".", "",
                  format_table(results), ""]  # fmt: skip
    return "\n".join(parts)


HEADLINE_MARKERS = ("<!-- headline table: written by gpat results --headline -->",
                    "<!-- end of the headline table -->")  # fmt: skip


def headline_table(directories: list[Path]) -> str:
    """One markdown table of the paper's layout (CD x1000 / PA % / SR %) with a row per
    planner of every run in ``directories``, each named with its weights where it has some
    (``gpat (general)``): the README's headline, from the same ``results.json`` files as
    :func:`results_document`. The runs must share their scenarios, samples and matching."""
    rows: dict[str, Any] = {}
    shared = None
    for directory in directories:
        path, results = read_results(directory)
        config = results.get("config", {})
        samples = tuple(json.dumps(config.get(k)) for k in
                        ("scenarios", "num", "seed", "data_dir", "matching", "scan"))  # fmt: skip
        if shared is not None and samples != shared:
            raise ValueError(
                f"{path}: other samples or scoring than {directories[0]} (scenarios, num, "
                f"seed, data, matching, scan must agree in one table)"
            )
        shared = samples
        for name, block in results["planners"].items():
            weights = (block.get("weights") or {}).get("weights")
            label = f"{name} ({weights})" if weights else name
            if label in rows:
                raise ValueError(f"{path}: {label} is in two of the runs; give each once")
            rows[label] = block
    scenarios = list(dict.fromkeys(s for p in rows.values() for s in p["scenarios"]))
    lines = ["| planner | " + " | ".join(_short(s) for s in scenarios) + " |",
             "|---|" + "---|" * len(scenarios)]  # fmt: skip
    lines += _rows(rows, scenarios, lambda b, s: _metrics_cell(b["scenarios"].get(s)))
    return "\n".join(lines)


def write_between_markers(path: Path, text: str) -> None:
    """Replace what lies between the :data:`HEADLINE_MARKERS` lines of the file ``path``
    with ``text``; a ValueError naming the file when it lacks them."""
    content = path.read_text()
    start, end = HEADLINE_MARKERS
    if (content.count(start) != 1 or content.count(end) != 1
            or content.index(start) > content.index(end)):  # fmt: skip
        raise ValueError(f"{path}: expected one {start!r} line and, after it, one {end!r}")
    head, rest = content.split(start)
    _, tail = rest.split(end)
    path.write_text(f"{head}{start}\n{text}\n{end}{tail}")
