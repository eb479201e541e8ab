"""Session-wide test settings: headless rendering, offline hub, one torch thread, no triton.

MuJoCo renders through Mesa's llvmpipe in this process, and triton's native library (pulled in
by ``torch._dynamo``) embeds a second LLVM that crashes next to it; see
:func:`optisight.server.grounded_sam.keep_triton_out`.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("TRANSFORMERS_OFFLINE", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")

from optisight.server.grounded_sam import keep_triton_out

keep_triton_out()
