"""Why episodes failed: one cause per failed episode, derived from its record and trace, and a
cause x category table.

The true trajectory of the record is classified against the episode's own scene (rebuilt from
its saved ``scenario.json``): each point lies in the **room** (the start room's polygon), at
the **exit** (within the exit's half width plus the success margin plus one robot diameter of
its threshold centre), **out** (the oracle's success region) or in a **dead end** (anything else
beyond the start room: a closet, a bathroom, a balcony). A failed episode gets the first cause
that applies, in this order:

* ``error``: the episode crashed.
* ``wrong doorway``: it claimed success while standing in a dead end.
* ``dead end``: it ended in a dead end without claiming success (stuck or out of budget there).
* ``false claim``: it claimed success anywhere else (short of the exit's margin, or back in the
  room, e.g. after re-localizing the doorway from the far side or after odometry drift).
* ``budget``: the action budget ran out.
* ``collision``: it gave up and the last recovery was entered on a collision.
* ``gave up``: it gave up otherwise (no exit found, no plannable path).

``dead-end entries`` counts, per category, the entries of the true trajectory into a dead end
(successful episodes included).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from optisight.errors import OptiSightError
from optisight.evaluation.records import EpisodeRecord
from optisight.evaluation.suite_runner import episode_dir
from optisight.evaluation.trace import read_trace
from optisight.reports.tables import Cell, Row, Table

log = logging.getLogger(__name__)

CAUSES: tuple[str, ...] = (
    "wrong doorway",
    "dead end",
    "false claim",
    "budget",
    "collision",
    "gave up",
    "error",
)
"""Failure causes, in the order they are tested (see the module docstring)."""

ROBOT_RADIUS_M = 0.18
"""Robot radius used when a record's configuration does not carry one, metres."""


@dataclass(frozen=True)
class EpisodeCause:
    """The diagnosis of one episode.

    Attributes:
        cause: One of :data:`CAUSES`, or ``None`` for a success.
        dead_end_entries: Entries of the true trajectory into a dead end.
    """

    cause: str | None
    dead_end_entries: int


def regions(record: EpisodeRecord, scenario: Any) -> list[str]:
    """The region (``room``, ``exit``, ``out``, ``dead end``) of every trajectory point."""
    from optisight.sim.oracle import Oracle

    scene = scenario.scene(record.seed)
    radius_m = float(
        record.config.get("sim_config", {}).get("robot_radius_m", ROBOT_RADIUS_M) or ROBOT_RADIUS_M
    )
    oracle = Oracle(scene, robot_radius_m=radius_m, success_margin_m=scenario.success_margin_m)
    centre, _, width_m = scene.exit_threshold()
    near_exit_m = width_m / 2 + scenario.success_margin_m + 2 * radius_m
    out: list[str] = []
    for x, y, *_ in record.trajectory:
        xy = np.array([x, y], dtype=float)
        if scene.start_room.contains(xy):
            out.append("room")
        elif oracle.is_success(xy):
            out.append("out")
        elif float(np.linalg.norm(xy - centre)) <= near_exit_m:
            out.append("exit")
        else:
            out.append("dead end")
    return out


def diagnose(
    record: EpisodeRecord, events: Sequence[dict[str, Any]], where: Sequence[str]
) -> EpisodeCause:
    """The cause of one episode from its record, trace ``events`` and trajectory regions."""
    entries = sum(1 for a, b in zip(["room", *where], where, strict=False) if b == "dead end" != a)
    m = record.metrics
    if record.error is not None or m is None:
        return EpisodeCause("error", entries)
    if m.success:
        return EpisodeCause(None, entries)
    final = where[-1] if where else "room"
    if final == "dead end":
        return EpisodeCause("wrong doorway" if m.claimed_success else "dead end", entries)
    if m.claimed_success:
        return EpisodeCause("false claim", entries)
    if m.outcome == "truncated":
        return EpisodeCause("budget", entries)
    recoveries = [e for e in events if e.get("type") == "recovery"]
    if recoveries and recoveries[-1].get("reason") == "collision":
        return EpisodeCause("collision", entries)
    return EpisodeCause("gave up", entries)


def diagnose_run(run_dir: Path | str, records: Sequence[EpisodeRecord]) -> list[EpisodeCause]:
    """The diagnosis of every record of an evaluation folder (in ``records`` order)."""
    from optisight.reports.episode import episode_scenario

    out: list[EpisodeCause] = []
    for rec in records:
        ep = episode_dir(Path(run_dir), rec.scenario_id, rec.seed)
        trace = ep / "trace.jsonl"
        events = read_trace(trace) if trace.is_file() else []
        try:
            where = regions(rec, episode_scenario(rec, ep)) if rec.trajectory else []
        except (OptiSightError, OSError, ValueError) as exc:  # no scene: room only
            log.warning(
                "%s seed %d: no scene for the diagnosis (%s)", rec.scenario_id, rec.seed, exc
            )
            where = []
        out.append(diagnose(rec, events, where))
    return out


def failure_table(
    records: Sequence[EpisodeRecord],
    causes: Sequence[EpisodeCause],
    categories: Sequence[str] = (),
) -> Table:
    """Causes x (categories, overall): failed episodes per cause, then dead-end entries.

    Args:
        records: The episodes.
        causes: Their diagnoses, in the same order.
        categories: Column order (e.g. that of the category table); categories of the records
            not listed follow, sorted.
    """
    seen = {r.category for r in records}
    cats = [c for c in categories if c in seen] + sorted(seen - set(categories))
    columns = [*cats, "overall"]

    def count(cause: str, cat: str) -> Cell:
        n = sum(
            1
            for r, c in zip(records, causes, strict=True)
            if c.cause == cause and cat in (r.category, "overall")
        )
        return Cell(float(n))

    rows = [Row(cause, "count", [count(cause, cat) for cat in columns]) for cause in CAUSES]
    entries = [
        Cell(
            float(
                sum(
                    c.dead_end_entries
                    for r, c in zip(records, causes, strict=True)
                    if cat in (r.category, "overall")
                )
            )
        )
        for cat in columns
    ]
    rows.append(Row("dead-end entries", "count", entries))
    episodes = [
        Cell(float(sum(1 for r in records if cat in (r.category, "overall")))) for cat in columns
    ]
    rows.append(Row("episodes", "count", episodes))
    return Table(
        columns=columns,
        rows=rows,
        caption=(
            "Failed episodes by cause (one cause each, derived from the trace and the true "
            "trajectory; see optisight.reports.failures), dead-end entries of the true "
            "trajectory, and episodes, per category."
        ),
    )
