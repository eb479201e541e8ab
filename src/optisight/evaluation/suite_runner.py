"""Run a suite: every (scenario, seed) episode, resumable, one JSON line per finished episode.

Layout of an evaluation folder ``DIR``::

    DIR/run.json                     the RunConfig identity, its hash, suite, seeds, versions
    DIR/results.jsonl                one EpisodeRecord per line, appended as each episode ends
    DIR/episodes/<scenario>/seed-NN/ trace.jsonl, metrics.json, scenario.json (the scenario
                                     file it ran), artefacts (trajectory.png ...)

Re-running with the same ``DIR`` skips every ``(scenario, seed)`` already in ``results.jsonl``
(a crashed episode counts as finished unless ``retry_errors``); a different configuration is
refused with an :class:`~optisight.errors.EvaluationError` naming the keys that differ.
Only the parent process writes ``results.jsonl`` (append + flush per record). One evaluation at
a time holds ``DIR`` (:mod:`~optisight.evaluation.outdir_lock`; a second refuses, or waits with
``wait=True``), and each episode folder appears only when complete
(:mod:`~optisight.evaluation.atomic`).
"""

from __future__ import annotations

import datetime as _dt
import json
import logging
import os
import shutil
import sys
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from optisight.errors import EvaluationError
from optisight.evaluation.aggregate import dedupe_latest
from optisight.evaluation.atomic import sweep_partials
from optisight.evaluation.config import RunConfig
from optisight.evaluation.executors import ArtefactHook, EpisodeTask, make_executor
from optisight.evaluation.outdir_lock import locks_out_dir
from optisight.evaluation.records import EpisodeRecord, config_hash

if TYPE_CHECKING:
    from optisight.scenarios.scenario import Scenario

log = logging.getLogger(__name__)

RUN_FILE = "run.json"
RESULTS_FILE = "results.jsonl"
EPISODES_DIR = "episodes"


def episode_dir(out_dir: Path, scenario_id: str, seed: int) -> Path:
    """The folder of one episode's artefacts."""
    return Path(out_dir) / EPISODES_DIR / scenario_id / f"seed-{seed:02d}"


def read_results(out_dir: Path) -> list[EpisodeRecord]:
    """Every record in ``DIR/results.jsonl``, in file order (duplicates kept).

    A torn last line (the process was killed while writing) is skipped with a warning.
    """
    path = Path(out_dir) / RESULTS_FILE
    if not path.exists():
        return []
    records = []
    lines = path.read_text(encoding="utf-8").splitlines()
    for i, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            records.append(EpisodeRecord.from_dict(json.loads(line)))
        except (json.JSONDecodeError, TypeError, KeyError) as exc:
            if i == len(lines) - 1:
                log.warning("ignoring a torn last line in %s (%s)", path, exc)
                continue
            raise EvaluationError(
                f"{path} line {i + 1} is not an episode record ({exc}); fix or remove that line"
            ) from exc
    return records


def load_records(out_dir: Path) -> list[EpisodeRecord]:
    """The latest record of each ``(scenario, seed)`` in ``DIR/results.jsonl``."""
    return dedupe_latest(read_results(out_dir))


def read_run_info(out_dir: Path) -> dict[str, Any] | None:
    """``DIR/run.json`` as a dict, or ``None`` when there is none."""
    path = Path(out_dir) / RUN_FILE
    return json.loads(path.read_text(encoding="utf-8")) if path.exists() else None


def config_diff(old: Mapping[str, Any], new: Mapping[str, Any]) -> list[str]:
    """Dotted keys whose values differ, as ``key: old -> new`` lines.

    >>> config_diff({"a": 1, "b": {"c": 2}}, {"a": 1, "b": {"c": 3}, "d": 4})
    ['b.c: 2 -> 3', 'd: <absent> -> 4']
    """
    flat_old, flat_new = dict(_flatten(old)), dict(_flatten(new))
    out = []
    for key in sorted(set(flat_old) | set(flat_new)):
        a, b = flat_old.get(key, "<absent>"), flat_new.get(key, "<absent>")
        if a != b:
            out.append(f"{key}: {a} -> {b}")
    return out


def _flatten(d: Mapping[str, Any], prefix: str = "") -> Iterator[tuple[str, Any]]:
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            yield from _flatten(v, key + ".")
        else:
            yield key, json.dumps(v, sort_keys=True) if isinstance(v, list) else v


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def _write_json(path: Path, data: dict[str, Any]) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    os.replace(tmp, path)


def _archive(out_dir: Path) -> Path:
    """Move a previous evaluation's files aside (``--force-new``); nothing is deleted."""
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    dest = out_dir / f"superseded-{stamp}"
    dest.mkdir()
    for name in (RUN_FILE, RESULTS_FILE, EPISODES_DIR):
        if (out_dir / name).exists():
            shutil.move(str(out_dir / name), str(dest / name))
    return dest


def _check_compatible(
    out_dir: Path, identity: dict[str, Any], chash: str, previous: list[EpisodeRecord]
) -> None:
    info = read_run_info(out_dir)
    old: dict[str, Any] | None = None
    if info is not None and info.get("config_hash") != chash:
        old = info.get("config", {})
    else:
        old = next((r.config for r in previous if r.config_hash != chash), None)
    if old is None:
        return
    diff = config_diff(old, identity)
    raise EvaluationError(
        f"{out_dir} holds an evaluation with another configuration; differing keys:\n  "
        + "\n  ".join(diff or ["(same keys, different hash: the record format changed)"])
        + "\nUse a new --out folder, or --force-new to move the old results aside and start over."
    )


def _torn_tail_repair(path: Path) -> None:
    """Cut a partial last line so that the next append starts on a fresh line."""
    if not path.exists() or path.stat().st_size == 0:
        return
    data = path.read_bytes()
    if data.endswith(b"\n"):
        return
    cut = data.rfind(b"\n") + 1
    log.warning("cutting a torn last line (%d bytes) from %s", len(data) - cut, path)
    with path.open("r+b") as fh:
        fh.truncate(cut)


def _check_values(scenarios: Sequence[Scenario]) -> list[Scenario]:
    from optisight.scenarios.scenario import Scenario

    for s in scenarios:
        if not isinstance(s, Scenario):
            raise EvaluationError(
                f"run_suite takes Scenario values, got {s!r}: resolve ids and files first with "
                "optisight.scenarios.loading.resolve_scenarios"
            )
    return list(scenarios)


def _seeds_of(scenario: Scenario, seeds: Sequence[int] | int | None) -> list[int]:
    if seeds is None:
        return list(scenario.seeds)
    if isinstance(seeds, int):
        if seeds < 1:
            raise EvaluationError(f"the number of runs must be at least 1, got {seeds}")
        if seeds > len(scenario.seeds):
            raise EvaluationError(
                f"{scenario.id} has {len(scenario.seeds)} seeds; ask for at most that many runs"
            )
        return list(scenario.seeds[:seeds])
    return [int(s) for s in seeds]


@locks_out_dir
def run_suite(
    scenarios: Sequence[Scenario],
    seeds: Sequence[int] | int | None,
    config: RunConfig,
    out_dir: Path | str,
    workers: int | None = None,
    executor: str = "local",
    ray_address: str | None = None,
    progress: bool = True,
    *,
    suite_name: str | None = None,
    retry_errors: bool = False,
    force_new: bool = False,
    on_episode_end: ArtefactHook | None = None,
    on_progress: Callable[[EpisodeRecord, bool], None] | None = None,
    wait: bool = False,
) -> list[EpisodeRecord]:
    """Run every ``(scenario, seed)`` episode and return the records of all of them.

    Args:
        scenarios: The scenario values (shipped to the workers as they are).
        seeds: Seeds for every scenario, or an int N (the first N seeds of each scenario), or
            ``None`` (all of each scenario's seeds).
        config: The run configuration (resolved before hashing).
        out_dir: The evaluation folder (created).
        workers: Parallel episodes (default: the number of CPU cores).
        executor: ``local`` (process pool; in-process for one worker) or ``ray``.
        ray_address: Address of a running Ray cluster; a local instance when ``None``.
        progress: Show a progress bar on stderr.
        suite_name: Recorded in ``run.json``.
        retry_errors: Run again the episodes whose latest record is an error.
        force_new: Move an existing evaluation in ``out_dir`` aside instead of resuming it.
        on_episode_end: Artefact hook for every episode (e.g.
            :func:`optisight.reports.episode.episode_artefacts`).
        on_progress: Called with ``(record, resumed)``: first for every episode kept from an
            earlier attempt (``resumed=True``), then as each new episode finishes.
        wait: When another evaluation holds ``out_dir``, wait for it instead of refusing.

    Returns:
        The latest record of every requested episode, in scenario then seed order (previous
        records included).

    Raises:
        EvaluationError: The folder holds an evaluation with another configuration, another
            evaluation is running in it (and ``wait`` is off), or a scenario is not a
            :class:`Scenario` value (e.g. an id string).
        KeyboardInterrupt: After a clean stop; finished records are kept.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cfg = config.resolved()
    identity = cfg.identity()
    chash = config_hash(identity)
    if force_new and ((out / RUN_FILE).exists() or (out / RESULTS_FILE).exists()):
        log.warning("previous evaluation moved to %s", _archive(out))
    previous = read_results(out)
    _check_compatible(out, identity, chash, previous)
    sweep_partials(out / EPISODES_DIR)

    resolved = list({sc.id: sc for sc in _check_values(scenarios)}.values())  # no duplicates
    wanted = [(sc, seed) for sc in resolved for seed in dict.fromkeys(_seeds_of(sc, seeds))]
    latest = {r.key: r for r in dedupe_latest(previous)}
    todo = [
        EpisodeTask(sc, seed, cfg, episode_dir(out, sc.id, seed), on_episode_end)
        for sc, seed in wanted
        if (sc.id, seed) not in latest or (retry_errors and _is_error(latest[(sc.id, seed)]))
    ]
    _write_run_info(out, identity, chash, suite_name, resolved, wanted, executor, workers)

    todo_keys = {t.key for t in todo}
    kept = {(sc.id, s) for sc, s in wanted if (sc.id, s) in latest} - todo_keys
    n_total, n_skip = len(wanted), len(kept)
    if n_skip:
        log.info("resuming %s: %d of %d episodes already finished", out, n_skip, n_total)
    n_workers = workers or os.cpu_count() or 1
    run = make_executor(executor, n_workers, ray_address)
    results_path = out / RESULTS_FILE
    _torn_tail_repair(results_path)
    bar = _progress(progress, n_total, n_skip)
    successes = sum(_succeeded(latest[k]) for k in kept)
    finished = n_skip
    if on_progress is not None:
        for sc, seed in wanted:
            if (sc.id, seed) in kept:
                on_progress(latest[(sc.id, seed)], True)

    with results_path.open("a", encoding="utf-8") as fh:

        def on_record(record: EpisodeRecord) -> None:
            nonlocal successes, finished
            fh.write(record.to_json() + "\n")
            fh.flush()
            latest[record.key] = record
            finished += 1
            successes += _succeeded(record)
            if bar is not None:
                bar.set_postfix_str(f"success {successes}/{finished}", refresh=False)
                bar.update(1)
            if on_progress is not None:
                on_progress(record, False)

        try:
            if todo:
                run(todo, on_record)
        except KeyboardInterrupt:
            log.warning(
                "interrupted: %d of %d episodes finished (kept in %s); run the same command "
                "again to resume",
                finished,
                n_total,
                results_path,
            )
            raise
        finally:
            if bar is not None:
                bar.close()
    return [latest[(sc.id, seed)] for sc, seed in wanted if (sc.id, seed) in latest]


def _is_error(record: EpisodeRecord) -> bool:
    return record.error is not None or record.metrics is None


def _succeeded(record: EpisodeRecord) -> bool:
    return record.metrics is not None and record.metrics.success


def _progress(enabled: bool, total: int, initial: int) -> Any:
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="episode", file=sys.stderr, dynamic_ncols=True)


def _write_run_info(
    out: Path,
    identity: dict[str, Any],
    chash: str,
    suite_name: str | None,
    scenarios: list[Scenario],
    wanted: list[tuple[Scenario, int]],
    executor: str,
    workers: int | None,
) -> None:
    from optisight.evaluation.runner import versions

    info = read_run_info(out) or {"started_at": _now(), "resumed_at": []}
    if (out / RESULTS_FILE).exists():
        info.setdefault("resumed_at", []).append(_now())
    known = dict.fromkeys(info.get("scenarios", []))
    known.update(dict.fromkeys(sc.id for sc in scenarios))
    seeds = sorted(set(info.get("seeds", [])) | {s for _, s in wanted})
    info.update(
        {
            "config": identity,
            "config_hash": chash,
            "suite": suite_name or info.get("suite"),
            "scenarios": list(known),
            "seeds": seeds,
            "executor": executor,
            "workers": workers or os.cpu_count() or 1,
            "versions": versions(identity),
        }
    )
    _write_json(out / RUN_FILE, info)
