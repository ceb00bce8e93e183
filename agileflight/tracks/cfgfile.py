"""Loading one section of configs/tracks/generator.yaml into a config dataclass."""
from __future__ import annotations

from pathlib import Path
from typing import TypeVar

from agileflight.config import ConfigError, apply_overrides, config_path, from_dict, load_yaml

T = TypeVar("T")


def default_generator_yaml() -> Path:
    return config_path("tracks", "generator.yaml")


def load_section(cls: type[T], section: str, path: str | Path | None = None,
                 overrides: list[str] | None = None) -> T:
    """`cls` from the `section` mapping of a generator YAML; errors name file and field.

    Overrides are `key=value` relative to the section (for example `smoothing=2.0`).
    """
    path = Path(path) if path is not None else default_generator_yaml()
    data = load_yaml(path)
    if section not in data:
        raise ConfigError(f"{path}: {section}: missing section")
    body = dict(data[section] or {})
    apply_overrides(body, overrides or [])
    try:
        return from_dict(cls, body, section)
    except ConfigError as e:
        raise ConfigError(f"{path}: {e}") from None
