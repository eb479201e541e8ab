"""OptiSight: VLM-guided embodied navigation with a state-driven Chain-of-Thought.

``import optisight`` loads only the core dependencies and has no side effects.
"""

from __future__ import annotations

__version__ = "0.1.0"

__all__ = ["__version__"]
