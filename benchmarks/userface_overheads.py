"""Costs of the user-facing outputs: Gymnasium env step rate, Rerun recording, HTML report.

    python benchmarks/userface_overheads.py [--scenario ID] [--seed N] [--steps N]

Prints one JSON object:

* ``env_random_steps_per_s``: random-policy steps per second through ``ExitRoomEnv`` at the
  evaluation's 320x240 (simulator, oracle geodesic and reward included), resets excluded;
  ``env_reset_s``: mean time of a reset (scene build, oracle), over ``env_resets`` resets;
* ``episode_wall_s`` / ``episode_with_rerun_wall_s``: the default pipeline's episode without
  and with the Rerun recorder, and ``rrd_bytes``, the recording's size;
* ``html_report_s`` / ``html_bytes``: ``report.html`` of a one-episode evaluation folder.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path
from typing import Any


def _env_rate(scenario: str, steps: int) -> dict[str, float]:
    from optisight.gym.env import ExitRoomEnv

    env = ExitRoomEnv(scenario=scenario, max_steps=steps + 1)
    env.reset(seed=0)
    env.action_space.seed(0)
    step_s = reset_s = 0.0
    resets = 0
    for _ in range(steps):
        action = env.action_space.sample()
        t0 = time.perf_counter()
        _, _, term, trunc, _ = env.step(action)
        t1 = time.perf_counter()
        step_s += t1 - t0
        if term or trunc:
            env.reset()
            reset_s += time.perf_counter() - t1
            resets += 1
    env.close()
    return {
        "env_random_steps_per_s": round(steps / step_s, 1),
        "env_reset_s": round(reset_s / max(resets, 1), 3),
        "env_resets": resets,
    }


def _episodes(scenario_id: str, seed: int, tmp: Path) -> dict[str, Any]:
    from optisight.evaluation.config import RunConfig
    from optisight.evaluation.runner import run_episode
    from optisight.evaluation.suite_runner import run_suite
    from optisight.reports.html import write_html_report
    from optisight.scenarios.suites import get_scenario
    from optisight.viz.recording import RerunRecorder

    scenario, cfg = get_scenario(scenario_id), RunConfig()
    t0 = time.perf_counter()
    run_episode(scenario, seed, cfg, tmp / "plain")
    plain = time.perf_counter() - t0
    recorder = RerunRecorder(tmp / "ep.rrd", "bench")
    t0 = time.perf_counter()
    run_episode(scenario, seed, cfg, tmp / "rerun", recorder.hooks())
    recorder.close()
    with_rerun = time.perf_counter() - t0
    from optisight.reports.episode import episode_artefacts

    run_suite(
        [scenario],
        [seed],
        cfg,
        tmp / "eval",
        workers=1,
        progress=False,
        on_episode_end=episode_artefacts,
    )
    t0 = time.perf_counter()
    page = write_html_report(tmp / "eval")
    html_s = time.perf_counter() - t0
    return {
        "episode_wall_s": round(plain, 2),
        "episode_with_rerun_wall_s": round(with_rerun, 2),
        "rrd_bytes": (tmp / "ep.rrd").stat().st_size,
        "html_report_s": round(html_s, 3),
        "html_bytes": page.stat().st_size,
    }


def main() -> None:
    """Parse the arguments, measure, print JSON."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="smoke-single-obstacle-v1")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--steps", type=int, default=100)
    a = p.parse_args()
    out: dict[str, Any] = {"scenario": a.scenario, "seed": a.seed}
    out.update(_env_rate(a.scenario, a.steps))
    with tempfile.TemporaryDirectory() as tmp:
        out.update(_episodes(a.scenario, a.seed, Path(tmp)))
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
