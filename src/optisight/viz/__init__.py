"""Rerun recordings of episodes (the ``viz`` extra: ``pip install 'optisight[viz]'``).

:class:`optisight.viz.recording.RerunRecorder` turns the episode runner's hooks into a
``.rrd`` recording with one ``step`` timeline; ``optisight run --rerun FILE.rrd`` and
``optisight eval --rerun-dir DIR`` use it.
"""

from __future__ import annotations

from typing import Any


def import_rerun() -> Any:
    """The ``rerun`` module, or a clear error naming the extra to install.

    Raises:
        MissingExtraError: ``rerun-sdk`` is not installed.
    """
    try:
        import rerun
    except ImportError as exc:
        from optisight.errors import MissingExtraError

        raise MissingExtraError("viz", "Rerun recording (--rerun, --rerun-dir)") from exc
    return rerun
