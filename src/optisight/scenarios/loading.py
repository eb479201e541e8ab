"""Reading, checking and writing scenario files, and finding a scenario by id or path.

* :func:`load_scenario_file` — one JSON/YAML file -> :class:`~.scenario.Scenario`;
* :func:`scenario_problems` — every problem of a file, each with its field path;
* :func:`resolve_scenario` / :func:`resolve_scenarios` — an id or a file (what the CLI takes);
* :func:`load_scenario_dir` — every file of a folder (one suite);
* :func:`dump_scenario` / :func:`export_scenarios` — write scenarios as files.

Every failure is one :class:`ScenarioFileError` naming the file and the field path (a file that
is not UTF-8, bad JSON/YAML, a field that does not validate, a referenced path that is missing or
outside the allowed root). Paths a file references (Habitat scene, dataset config, navmesh)
resolve against the file's folder and must stay inside ``root`` (default: that folder's tree)
unless ``allow_outside_root``.

Files without ``format_version`` that name a ``habitat`` scene are the earlier external-scenario
format; they are read as before (their problems keep the old field names).
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from optisight.errors import SceneSpecError
from optisight.scenarios.file_format import FORMAT_VERSION, HabitatScene, ScenarioFile
from optisight.scenarios.scenario import Scenario, scenario_from_file

SUFFIXES: tuple[str, ...] = (".json", ".yaml", ".yml")
"""File suffixes of scenario files."""

SCENE_SUFFIXES = (".glb", ".gltf", ".ply", ".obj", ".json", ".navmesh", ".house", ".basis")
"""Suffixes that make a Habitat ``scene`` value a file rather than a dataset scene handle."""

_UNION_FIELDS = ("scene", "success")
_LEGACY_NAMES: dict[tuple[str, ...], str] = {
    ("scene",): "habitat",
    ("success", "polygon"): "exit_region",
}


class ScenarioFileError(SceneSpecError):
    """A scenario file cannot be used; ``problems`` lists each as ``field.path: message``.

    Args:
        what: The file (or ``scenario``) the problems are in.
        problems: One line per problem.
    """

    def __init__(self, what: str, problems: Sequence[str]) -> None:
        self.what = what
        self.problems = tuple(problems)
        super().__init__(f"invalid {what}:\n" + "\n".join(f"  {p}" for p in self.problems))


def read_document(path: Path) -> Any:
    """The parsed content of a JSON or YAML file.

    Raises:
        ScenarioFileError: Unreadable, not UTF-8, or not valid JSON/YAML (with the position).
    """
    what = f"scenario file {path}"
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ScenarioFileError(
            what, [f"(file): cannot read scenario file: {exc.strerror}"]
        ) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioFileError(
            what, [f"(file): not UTF-8 text (byte {exc.start}); save the file as UTF-8"]
        ) from None
    kind = "yaml" if path.suffix in (".yaml", ".yml") else "json"
    try:
        if kind == "yaml":
            import yaml

            return yaml.safe_load(text)
        return json.loads(text)
    except Exception as exc:  # yaml.YAMLError / json.JSONDecodeError: report both uniformly
        detail = " ".join(str(exc).split())
        raise ScenarioFileError(what, [f"(file): not valid {kind}: {detail}"]) from None


def _is_legacy(data: Any) -> bool:
    return isinstance(data, dict) and "format_version" not in data and "habitat" in data


def _migrate_legacy(data: dict[str, Any]) -> dict[str, Any]:
    """The earlier external-scenario layout in the current format (unknown keys kept)."""
    out = {k: v for k, v in data.items() if k not in ("habitat", "exit_region", "schema_version")}
    out["format_version"] = FORMAT_VERSION
    habitat = data["habitat"]
    out["scene"] = {"kind": "habitat", **habitat} if isinstance(habitat, dict) else habitat
    if "exit_region" in data:
        out["success"] = {"kind": "region", "polygon": data["exit_region"]}
    if data.get("schema_version", 1) != 1:
        out["schema_version"] = data["schema_version"]  # reported as an unknown field
    return out


def _field_path(loc: tuple[Any, ...], legacy: bool) -> str:
    parts = [str(p) for p in loc]
    if len(parts) > 1 and parts[0] in _UNION_FIELDS:
        parts.pop(1)  # the discriminator tag pydantic puts into the location
    if legacy:
        for prefix, name in sorted(_LEGACY_NAMES.items(), key=lambda kv: -len(kv[0])):
            if tuple(parts[: len(prefix)]) == prefix:
                parts = [name, *parts[len(prefix) :]]
                break
    return ".".join(parts) or "(top level)"


def validation_problems(exc: ValidationError, legacy: bool = False) -> list[str]:
    """One ``field.path: message`` line per pydantic error."""
    return [f"{_field_path(tuple(e['loc']), legacy)}: {e['msg']}" for e in exc.errors()]


def _resolve_path(
    base: Path, value: str, field: str, what: str, root: Path | None
) -> tuple[Path | None, str | None]:
    """``(resolved file, None)`` or ``(None, problem)``; ``root=None`` allows any path."""
    p = Path(value).expanduser()
    p = (p if p.is_absolute() else base / p).resolve()
    if root is not None and not p.is_relative_to(root.resolve()):
        return None, (
            f"{field}: {p} is outside the allowed folder {root.resolve()}; move the {what} "
            "under it, or allow any path (allow_outside_root / --allow-any-path)"
        )
    if not p.is_file():
        return None, (
            f"{field}: {what} not found: {p} (relative paths resolve against the scenario "
            f"file's folder {base})"
        )
    return p, None


def resolve_habitat_paths(
    scene: HabitatScene, base: Path, root: Path | None, prefix: str = "scene"
) -> tuple[HabitatScene, list[str]]:
    """The Habitat reference with its paths made absolute, and the problems found.

    ``scene`` may be a dataset scene handle (not a file) when ``scene_dataset_config`` is set
    and it does not look like a path.
    """
    problems: list[str] = []
    dataset = navmesh = None
    if scene.scene_dataset_config:
        dataset, err = _resolve_path(
            base,
            scene.scene_dataset_config,
            f"{prefix}.scene_dataset_config",
            "scene dataset config",
            root,
        )
        problems += [err] if err else []
    if scene.navmesh:
        navmesh, err = _resolve_path(base, scene.navmesh, f"{prefix}.navmesh", "navmesh", root)
        problems += [err] if err else []
    looks_like_file = (
        "/" in scene.scene or "\\" in scene.scene or Path(scene.scene).suffix in SCENE_SUFFIXES
    )
    scene_value = scene.scene
    if scene.scene_dataset_config is None or looks_like_file:
        path, err = _resolve_path(base, scene.scene, f"{prefix}.scene", "scene file", root)
        if err and scene.scene_dataset_config is None and "not found" in err:
            err += "; a dataset scene handle needs scene_dataset_config"
        problems += [err] if err else []
        scene_value = str(path) if path else scene.scene
    resolved = scene.model_copy(
        update={
            "scene": scene_value,
            "scene_dataset_config": str(dataset) if dataset else scene.scene_dataset_config,
            "navmesh": str(navmesh) if navmesh else scene.navmesh,
        }
    )
    return resolved, problems


def scenario_from_dict(
    data: Any,
    base_dir: str | Path = ".",
    what: str = "scenario",
    *,
    root: str | Path | None = None,
    allow_outside_root: bool = False,
    check_paths: bool = True,
) -> Scenario:
    """Validate scenario data; referenced paths resolve against ``base_dir``.

    Args:
        data: The parsed file content.
        base_dir: Folder that relative paths are relative to.
        what: Names the input in errors (the file path).
        root: Folder referenced paths must stay in (default ``base_dir``).
        allow_outside_root: Allow referenced paths anywhere.
        check_paths: Resolve and check referenced paths (``False``: keep them as written, for
            drawing a saved record's scenario).

    Raises:
        ScenarioFileError: Every problem, each with its field path.
    """
    legacy = _is_legacy(data)
    try:
        model = ScenarioFile.model_validate(_migrate_legacy(data) if legacy else data)
    except ValidationError as exc:
        problems = validation_problems(exc, legacy)
        if isinstance(data, dict) and "format_version" not in data and not legacy:
            problems.append(
                f"format_version: add 'format_version: {FORMAT_VERSION}' (this "
                "file predates the versioned format or is not a scenario file)"
            )
        raise ScenarioFileError(what, problems) from None
    if check_paths and isinstance(model.scene, HabitatScene):
        base = Path(base_dir)
        allowed = None if allow_outside_root else Path(root if root is not None else base)
        scene, problems = resolve_habitat_paths(
            model.scene, base, allowed, "habitat" if legacy else "scene"
        )
        if problems:
            raise ScenarioFileError(what, problems)
        model = model.model_copy(update={"scene": scene})
    return scenario_from_file(model)


def load_scenario_file(
    path: str | Path,
    *,
    root: str | Path | None = None,
    allow_outside_root: bool = False,
    check_paths: bool = True,
) -> Scenario:
    """Load one scenario file (JSON or YAML); see :func:`scenario_from_dict` for the options.

    Raises:
        ScenarioFileError: The file cannot be read, parsed or validated.
    """
    p = Path(path)
    data = read_document(p)
    scenario = scenario_from_dict(
        data,
        p.parent,
        f"scenario file {p}",
        root=root,
        allow_outside_root=allow_outside_root,
        check_paths=check_paths,
    )
    from dataclasses import replace

    return replace(scenario, source=p.resolve())


def scenario_problems(path: str | Path, allow_outside_root: bool = False) -> list[str]:
    """Every problem of a scenario file as ``field.path: message`` (empty when it is valid).

    Beyond the fields, a plan must build a valid scene for the first seed and the nominal start
    must lie in its start room.
    """
    try:
        scenario = load_scenario_file(path, allow_outside_root=allow_outside_root)
    except ScenarioFileError as exc:
        return list(exc.problems)
    if scenario.external is not None:
        return []
    try:
        spec = scenario.scene(scenario.seeds[0])
    except SceneSpecError as exc:
        return [f"scene.plan: {' '.join(str(exc).split())}"]
    if not spec.start_room.contains(scenario.start.xy):
        return [f"start: ({scenario.start.x_m}, {scenario.start.y_m}) is outside the start room"]
    return []


def looks_like_file(ref: str) -> bool:
    """True when ``ref`` names a scenario file (a known suffix or a folder part), not an id.

    >>> looks_like_file("smoke-turn-around-v1"), looks_like_file("scenarios/turn.yaml")
    (False, True)
    """
    return Path(ref).suffix in SUFFIXES or "/" in ref or "\\" in ref


def resolve_scenario(ref: str | Path, *, allow_outside_root: bool = False) -> Scenario:
    """A built-in scenario by id, or the scenario of a file (``.json``/``.yaml``/``.yml``).

    Raises:
        ConfigError: An unknown id (with close matches) or an invalid file.
    """
    if isinstance(ref, Path) or looks_like_file(ref):
        return load_scenario_file(ref, allow_outside_root=allow_outside_root)
    from optisight.scenarios.suites import get_scenario

    return get_scenario(ref)


def resolve_scenarios(
    refs: Iterable[str | Path], *, allow_outside_root: bool = False
) -> list[Scenario]:
    """:func:`resolve_scenario` of each reference, in order."""
    return [resolve_scenario(r, allow_outside_root=allow_outside_root) for r in refs]


def load_scenario_dir(folder: str | Path, *, allow_outside_root: bool = False) -> list[Scenario]:
    """Every scenario file in ``folder`` (sorted by name), as one suite.

    Raises:
        ScenarioFileError: The folder has no scenario file, a file is invalid, or two files
            share an id.
    """
    d = Path(folder)
    if not d.is_dir():
        raise ScenarioFileError(f"scenario folder {d}", ["(folder): not a folder"])
    files = sorted(p for p in d.iterdir() if p.suffix in SUFFIXES and p.is_file())
    if not files:
        raise ScenarioFileError(
            f"scenario folder {d}", [f"(folder): no scenario files ({', '.join(SUFFIXES)})"]
        )
    scenarios = [load_scenario_file(p, allow_outside_root=allow_outside_root) for p in files]
    seen: dict[str, Path] = {}
    for p, s in zip(files, scenarios, strict=True):
        if s.id in seen:
            raise ScenarioFileError(
                f"scenario folder {d}", [f"id: {s.id!r} is in both {seen[s.id].name} and {p.name}"]
            )
        seen[s.id] = p
    return scenarios


def scenario_document(scenario: Scenario) -> dict[str, Any]:
    """The JSON-ready file content of a scenario (unset optional fields left out)."""
    return scenario.to_file().model_dump(mode="json", exclude_none=True)


def dump_scenario(scenario: Scenario, path: str | Path) -> Path:
    """Write a scenario as a JSON or YAML file (by suffix); returns the path."""
    p = Path(path)
    if p.suffix not in SUFFIXES:
        raise ScenarioFileError(f"scenario file {p}", [f"(file): use one of {', '.join(SUFFIXES)}"])
    doc = scenario_document(scenario)
    if p.suffix == ".json":
        text = json.dumps(doc, indent=2) + "\n"
    else:
        import yaml

        text = yaml.safe_dump(doc, sort_keys=False, allow_unicode=True, default_flow_style=None)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(text, encoding="utf-8")
    return p


def export_scenarios(
    scenarios: Iterable[Scenario], out_dir: str | Path, fmt: str = "json"
) -> list[Path]:
    """Write each scenario as ``out_dir/<id>.<fmt>``; returns the paths."""
    if fmt not in ("json", "yaml"):
        raise ScenarioFileError("export", [f"format: use json or yaml, got {fmt!r}"])
    return [dump_scenario(s, Path(out_dir) / f"{s.id}.{fmt}") for s in scenarios]
