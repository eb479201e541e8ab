"""Without the ``video`` extra, asking for a video fails before any episode runs."""

from __future__ import annotations

import sys

import pytest

from optisight.errors import MissingExtraError
from optisight.reports.video import VideoRecorder


def test_missing_ffmpeg_names_the_video_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # find_spec -> None: not installed
    with pytest.raises(MissingExtraError, match=r"pip install 'optisight\[video\]'"):
        VideoRecorder()


def test_recorder_builds_when_the_extra_is_installed() -> None:
    pytest.importorskip("imageio_ffmpeg")
    assert VideoRecorder(fps=4.0).frames == []


def test_torch_extras_name_the_pinned_torch_command() -> None:
    message = str(MissingExtraError("server", "the perception server"))
    assert "pip install torch==2.14.1 torchvision==0.29.1 && pip install 'optisight[server]'" in (
        message
    )
    assert "torch" not in str(MissingExtraError("ray", "the ray executor"))
