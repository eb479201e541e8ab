"""Recording chosen episodes to Rerun files: what ``run --rerun`` and ``eval --rerun-dir`` call.

``eval`` runs its episodes in worker processes without per-step hooks; the episodes picked with
``--rerun-episodes`` are run once more in the main process with the recorder attached. An
episode is reproducible from (scenario, seed, config), so the recording shows the evaluated
episode; :func:`record_episodes` checks that the metrics agree and warns when they do not.
"""

from __future__ import annotations

import logging
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from optisight.errors import ConfigError
from optisight.evaluation.config import RunConfig
from optisight.evaluation.records import EpisodeRecord
from optisight.evaluation.runner import run_episode
from optisight.scenarios.scenario import Scenario
from optisight.viz.recording import RerunRecorder

log = logging.getLogger(__name__)


def parse_episode_list(text: str) -> list[tuple[str, int]]:
    """``"ID:SEED,ID:SEED"`` as ``[(id, seed), ...]``.

    >>> parse_episode_list("smoke-turn-around-v1:0, smoke-closet-door-v1:3")
    [('smoke-turn-around-v1', 0), ('smoke-closet-door-v1', 3)]

    Raises:
        ConfigError: An item is not ``ID:SEED`` with an integer seed.
    """
    out = []
    for item in (part.strip() for part in text.split(",")):
        if not item:
            continue
        sid, sep, seed = item.rpartition(":")
        if not sep or not sid or not seed.strip().lstrip("-").isdigit():
            raise ConfigError(f"--rerun-episodes wants ID:SEED[,ID:SEED...], got {item!r}")
        out.append((sid, int(seed)))
    return out


def open_hint(path: Path) -> str:
    """How to look at a recording file."""
    return f"open the recording with: rerun {path}"


def episode_file(rerun_dir: Path, scenario_id: str, seed: int) -> Path:
    """Where ``eval --rerun-dir`` writes one episode's recording."""
    return Path(rerun_dir) / f"{scenario_id}-seed-{seed:02d}.rrd"


def choose_episodes(
    records: Sequence[EpisodeRecord], wanted: Sequence[tuple[str, int]] | None
) -> list[tuple[str, int]]:
    """The episodes to record: ``wanted``, or by default every episode that did not succeed.

    Raises:
        ConfigError: A wanted episode is not part of the evaluation.
    """
    keys = [r.key for r in records]
    if wanted is None:
        return [r.key for r in records if r.metrics is None or not r.metrics.success]
    missing = [f"{s}:{n}" for s, n in wanted if (s, n) not in keys]
    if missing:
        raise ConfigError(
            f"--rerun-episodes names episodes that are not in this evaluation: {', '.join(missing)}"
        )
    return list(wanted)


def record_episodes(
    episodes: Sequence[tuple[Scenario, int]],
    config: RunConfig,
    rerun_dir: Path,
    records: Sequence[EpisodeRecord] = (),
) -> list[Path]:
    """Run each ``(scenario, seed)`` with a recorder and write its ``.rrd`` into ``rerun_dir``.

    Args:
        episodes: The episodes to record.
        config: The evaluation's run configuration.
        rerun_dir: The output folder (created).
        records: The evaluation's records, to check the re-run against.

    Returns:
        The recording files, in order.
    """
    by_key = {r.key: r for r in records}
    paths = []
    for scenario, seed in episodes:
        path = episode_file(rerun_dir, scenario.id, seed)
        recorder = RerunRecorder(path, f"{scenario.id} seed {seed}")
        with tempfile.TemporaryDirectory(prefix="optisight-rerun-") as tmp:
            record = run_episode(scenario, seed, config, Path(tmp), recorder.hooks())
        recorder.close()
        _check_same(by_key.get((scenario.id, seed)), record)
        paths.append(path)
    return paths


def _check_same(evaluated: EpisodeRecord | None, rerun: EpisodeRecord) -> None:
    if evaluated is None or evaluated.metrics is None or rerun.metrics is None:
        return
    a, b = _comparable(evaluated.metrics), _comparable(rerun.metrics)
    if a != b:
        log.warning(
            "the recorded run of %s seed %d differs from the evaluated one (%s vs %s); "
            "the evaluation's configuration or code may have changed",
            rerun.scenario_id,
            rerun.seed,
            a,
            b,
        )


def _comparable(m: Any) -> tuple[Any, ...]:
    return (m.outcome, m.total_steps, m.total_distance_m, m.collisions)
