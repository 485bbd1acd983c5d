"""Input checks shared by every package (the lowest layer, so all may import it).

Every check raises :class:`ValueError` naming the offending field, so a user
who mistyped a parameter learns which one and what was expected. Booleans are
refused as numbers (``float(True)`` is 1.0, never what a user meant).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np


def require_finite(name: str, value: float) -> float:
    """Return ``value`` as a float, or raise if it is not a finite number."""
    if isinstance(value, bool):
        raise ValueError(f"{name} must be a number, got {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(number):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return number


def require_positive(name: str, value: float) -> float:
    """Return ``value`` as a float, or raise unless it is finite and > 0."""
    number = require_finite(name, value)
    if number <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return number


def require_nonnegative(name: str, value: float) -> float:
    """Return ``value`` as a float, or raise unless it is finite and >= 0."""
    number = require_finite(name, value)
    if number < 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return number


def require_finite_array(name: str, values: Iterable[float] | np.ndarray) -> np.ndarray:
    """Return ``values`` as a float array, or raise if any entry is NaN/inf."""
    try:
        array = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of numbers") from None
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must contain only finite numbers (found NaN or inf)")
    return array


def field_path(parts: Sequence[int | str]) -> str:
    """A configuration field's path as users read it.

    ``("performance", 2, "weight", "makeweight")`` ->
    ``"performance[2].weight.makeweight"`` (pydantic's ``loc`` tuples and the
    sweep's parameter paths both use this form).
    """
    text = ""
    for part in parts:
        if isinstance(part, int):
            text += f"[{part}]"
        else:
            text += f".{part}" if text else str(part)
    return text


def _unique_mapping(loader, node, deep=False):
    import yaml

    mapping: dict = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in mapping:
            raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r} (a later value would "
                                                    f"silently replace the first)", key_node.start_mark)
        mapping[key] = loader.construct_object(value_node, deep=deep)
    return mapping


def unique_key_loader():
    """A safe loader class (libyaml's `yaml.CSafeLoader` where available, else `yaml.SafeLoader`) that refuses
    duplicate mapping keys (PyYAML keeps the last silently).

    Every YAML file the toolkit reads (weights, experiments, sweeps) goes
    through a loader of this class, so a duplicated key is an error naming
    the key and its line rather than a dropped value.
    """
    global _UNIQUE_KEY_LOADER
    if _UNIQUE_KEY_LOADER is None:
        import yaml

        # libyaml's parser where PyYAML was built with it (the same SafeConstructor and
        # resolver; a weights file parses ~15x faster)
        class UniqueKeySafeLoader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
            pass

        UniqueKeySafeLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _unique_mapping)
        _UNIQUE_KEY_LOADER = UniqueKeySafeLoader
    return _UNIQUE_KEY_LOADER


_UNIQUE_KEY_LOADER = None


def yaml_problem(error: Exception) -> str:
    """One line for a PyYAML error: ``line L, column C: problem`` (its own text spans several lines)."""
    mark = getattr(error, "problem_mark", None)
    problem = getattr(error, "problem", None) or str(error)
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    return where + " ".join(str(problem).split())
