"""Headless-renderer checks for Habitat-Sim: turn its EGL failures into a clear error.

Habitat-Sim (through Magnum) does not raise when it cannot create an OpenGL context: it prints
``unable to find EGL device`` / ``Unable to create windowless context`` and ends the process.
:func:`probe_renderer` therefore builds a 16x16 scene-less simulator in a child process first and
turns such an ending into a :class:`~optisight.errors.RendererError` whose message says what to
change; :func:`renderer_error_message` does the classifying (pure, tested without Habitat).
"""

from __future__ import annotations

import logging
import os
import subprocess
import sys
import threading

from optisight.errors import RendererError, SimulatorError

log = logging.getLogger(__name__)

EGL_FAILURE_MARKERS: tuple[str, ...] = (
    "unable to find egl device",
    "unable to find cuda device",
    "unable to create windowless context",
    "windowlesscontext",
    "eglinitialize",
    "eglquerydevices",
    "egl_bad",
    "no egl devices",
    "failed to create opengl context",
)
"""Lower-case fragments of Magnum/Habitat output that mean "no usable GL context"."""

_PROBE_SCRIPT = """
import sys
import habitat_sim
backend = habitat_sim.SimulatorConfiguration()
backend.scene_id = "NONE"
backend.gpu_device_id = int(sys.argv[1])
spec = habitat_sim.CameraSensorSpec()
spec.uuid = "probe"
spec.sensor_type = habitat_sim.SensorType.COLOR
spec.resolution = [16, 16]
agent = habitat_sim.agent.AgentConfiguration()
agent.sensor_specifications = [spec]
sim = habitat_sim.Simulator(habitat_sim.Configuration(backend, [agent]))
sim.get_sensor_observations()
sim.close()
print("optisight-probe-ok")
"""

PROBED_ENV = "OPTISIGHT_HABITAT_PROBED"
"""Environment variable listing the devices a parent process already probed successfully
(comma-separated); worker processes inherit it and skip their own probe."""

_probed: dict[int, bool] = {}
_probe_lock = threading.Lock()


def _probed_by_parent(gpu_device_id: int) -> bool:
    listed = os.environ.get(PROBED_ENV, "")
    return str(gpu_device_id) in {x.strip() for x in listed.split(",") if x.strip()}


def _remember_probe(gpu_device_id: int) -> None:
    _probed[gpu_device_id] = True
    listed = {x.strip() for x in os.environ.get(PROBED_ENV, "").split(",") if x.strip()}
    listed.add(str(gpu_device_id))
    os.environ[PROBED_ENV] = ",".join(sorted(listed))


def renderer_error_message(output: str, gpu_device_id: int) -> str | None:
    """The advice for a Habitat renderer failure, or ``None`` if ``output`` is not one.

    >>> renderer_error_message("WindowlessContext: Unable to create windowless context", 0)[:40]
    'Habitat-Sim could not create an OpenGL c'
    >>> renderer_error_message("Segmentation fault in PhysX", 0) is None
    True
    """
    low = output.lower()
    if not any(m in low for m in EGL_FAILURE_MARKERS):
        return None
    tail = "\n".join(line for line in output.strip().splitlines()[-6:])
    others = [d for d in (-1, 0, 1) if d != gpu_device_id][:2]
    return (
        "Habitat-Sim could not create an OpenGL context (headless EGL) on "
        f"gpu_device_id={gpu_device_id}. Try, in this order:\n"
        f"  * another device: --habitat-gpu-device {others[0]} (or {others[1]}); from Python "
        f"SimConfig(habitat_gpu_device_id={others[0]}). -1 selects no CUDA device and lets EGL "
        "pick one (Mesa's llvmpipe on a machine without a GPU);\n"
        "  * point the GL vendor library at your driver, e.g. export "
        "__EGL_VENDOR_LIBRARY_FILENAMES=/usr/share/glvnd/egl_vendor.d/10_nvidia.json "
        "(or 50_mesa.json for Mesa), and check that CUDA_VISIBLE_DEVICES exposes the GPU;\n"
        "  * run the same episode on the built-in backend instead: --sim mujoco.\n"
        f"Habitat said:\n{tail}"
    )


def probe_renderer(gpu_device_id: int, timeout_s: float = 120.0) -> None:
    """Check once per process and device that Habitat-Sim can render headless.

    The result is cached: later calls in the process (and in child processes, through
    :data:`PROBED_ENV`) return at once. Only a success is cached.

    Raises:
        RendererError: The GL context could not be created (with set-up advice).
        SimulatorError: The probe failed for another reason (its output is included).
    """
    with _probe_lock:
        if _probed.get(gpu_device_id) or _probed_by_parent(gpu_device_id):
            _probed[gpu_device_id] = True
            return
        try:
            proc = subprocess.run(
                [sys.executable, "-c", _PROBE_SCRIPT, str(gpu_device_id)],
                capture_output=True,
                text=True,
                timeout=timeout_s,
                env=dict(os.environ),
                check=False,
            )
        except subprocess.TimeoutExpired:
            raise SimulatorError(
                f"the Habitat-Sim renderer probe did not finish within {timeout_s:g} s; raise "
                "HabitatConfig.probe_timeout_s or set HabitatConfig(probe_renderer=False)"
            ) from None
        output = (proc.stdout or "") + "\n" + (proc.stderr or "")
        if proc.returncode == 0 and "optisight-probe-ok" in output:
            _remember_probe(gpu_device_id)
            log.debug("habitat renderer probe ok on gpu %d", gpu_device_id)
            return
        advice = renderer_error_message(output, gpu_device_id)
        if advice is not None:
            raise RendererError(advice)
        tail = "\n".join(output.strip().splitlines()[-12:])
        raise SimulatorError(
            f"Habitat-Sim failed to start (exit code {proc.returncode}) on gpu_device_id="
            f"{gpu_device_id}; its output ends with:\n{tail}"
        )
