"""Server tests: offline Hugging Face hub, one torch thread, tiny models built on first use."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")


class TinyModels:
    """Name -> tiny checkpoint directory; each model is built the first time it is asked for."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self._paths: dict[str, Path] = {}

    def __getitem__(self, name: str) -> Path:
        if name not in self._paths:
            from optisight.server.tiny import make_tiny

            self._paths.update(make_tiny(self.root, [name]))
        return self._paths[name]


@pytest.fixture(scope="session")
def tiny_models(tmp_path_factory: pytest.TempPathFactory) -> TinyModels:
    """Tiny random-weight checkpoints (skips when torch / transformers are missing)."""
    torch = pytest.importorskip("torch")
    pytest.importorskip("transformers")
    torch.set_num_threads(1)
    return TinyModels(tmp_path_factory.mktemp("tiny"))
