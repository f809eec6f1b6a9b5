"""Scenario files: TOML validated by pydantic v2 models.

Each room defines the models of its own scenario section (``environment.config``,
``nav.config`` ...) on top of :class:`StrictModel`; this module holds the shared base and the
loader, so every scenario file fails the same way: an error that names the offending key.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ConfigDict, ValidationError

M = TypeVar("M", bound=BaseModel)


class ConfigError(ValueError):
    """A scenario file or option is invalid; the message names the key and the problem."""


class UnknownNameError(KeyError, ValueError):
    """A name that is not in a registry (gravity model, allocator, preset, layout ...).

    A KeyError for code that looks names up, and a ValueError (a user error) for the command
    line; its message lists the known names.
    """

    def __str__(self) -> str:  # KeyError would quote the whole message
        return str(self.args[0]) if self.args else ""


class StrictModel(BaseModel):
    """Base of every scenario model: unknown keys are errors, and a loaded model is frozen.

    Change a loaded model through :func:`apply_overrides` (a validated copy); assignment raises,
    and ``model_copy(update=...)`` (not validated) is not used for overrides.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)


def format_validation_error(err: ValidationError, source: str) -> str:
    """pydantic's error as lines that name each offending key (dotted path) and the problem."""
    return _format_validation_error(err, source)


def _format_validation_error(err: ValidationError, source: str) -> str:
    lines = [f"invalid scenario {source}:"]
    for e in err.errors():
        key = ".".join(str(p) for p in e["loc"]) or "<root>"
        msg = e["msg"]
        if e["type"] == "extra_forbidden":
            msg = "unknown key"
        msg = msg.removeprefix("Value error, ")
        lines.append(f"  {key}: {msg} (got {e.get('input')!r})")
    return "\n".join(lines)


def validate_config(model: type[M], data: dict[str, Any], source: str = "<dict>") -> M:
    """Validate a mapping against a scenario model.

    Parameters
    ----------
    model : type
        A :class:`StrictModel` subclass.
    data : dict
        The parsed mapping (for example from TOML).
    source : str
        Where the data came from, for the error message.

    Raises
    ------
    ConfigError
        Naming every offending key (dotted path) and why.
    """
    try:
        return model.model_validate(data)
    except ValidationError as err:
        raise ConfigError(_format_validation_error(err, source)) from None


def load_toml(path: str | Path, model: type[M], section: str | None = None) -> M:
    """Read a TOML scenario file and validate it (or one top-level table of it).

    Parameters
    ----------
    path : str or Path
        The TOML file.
    model : type
        The pydantic model to validate against.
    section : str, optional
        Validate only this top-level table (for example ``"environment"``).

    Raises
    ------
    ConfigError
        If the file is missing, is not valid TOML, lacks ``section`` or fails validation.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"scenario file not found: {path}")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"scenario file {path} is not valid TOML: {err}") from None
    if section is not None:
        if section not in data:
            raise ConfigError(f"scenario file {path} has no [{section}] table")
        data = data[section]
    return validate_config(model, data, source=str(path))


def apply_overrides(model: M, overrides: Mapping[str, Any], source: str = "override") -> M:
    """A copy of ``model`` with dotted-key ``overrides`` applied, validated again in full.

    ``{"tracking.filter": "ekf", "seed": 3}`` sets ``model.tracking.filter`` and ``model.seed``.
    Unlike pydantic's ``model_copy(update=...)`` every value (and every cross-field rule) is
    checked. A value of ``None`` sets the field to None; an option the user did not give should
    not be passed at all. Fields the model did not set explicitly stay unset, so that layered
    defaults (a preset under a partial scenario table) keep working.

    Raises
    ------
    ConfigError
        Naming the offending dotted key, or a key the model does not have.
    """
    data = model.model_dump(mode="python", exclude_unset=True)
    for dotted, value in overrides.items():
        parts = dotted.split(".")
        node, current = data, model
        for depth, part in enumerate(parts):
            fields = getattr(type(current), "model_fields", None)
            if fields is not None and part not in fields:
                # a field spelled by its alias (e.g. "return" for ``return_``)
                names = {f.alias: n for n, f in fields.items() if f.alias}
                if part not in names:
                    where = ".".join(parts[: depth + 1])
                    raise ConfigError(f"invalid {source}: unknown scenario key {where!r}")
                part = names[part]
            if depth == len(parts) - 1:
                node[part] = value
                break
            current = getattr(current, part, None)
            if not isinstance(node.get(part), dict):
                dump = getattr(current, "model_dump", None)
                node[part] = {} if dump is None else dump(mode="python", exclude_unset=True)
            node = node[part]
    return validate_config(type(model), data, source=source)
