"""Configs as JSON: the canonical text a key hashes and a sidecar stores, and back."""

from __future__ import annotations

import dataclasses
import json

from hnnbook.config.data import DataConfig
from hnnbook.config.protocol import (
    BandsConfig,
    ChaosConfig,
    DrawsConfig,
    ExperimentConfig,
    GridConfig,
    ModelConfig,
    RoundoffConfig,
    SweepConfig,
    TrainConfig,
)

_TYPES = {c.__name__: c for c in (DataConfig, ModelConfig, TrainConfig, ExperimentConfig, GridConfig, SweepConfig,
                                   DrawsConfig, RoundoffConfig, BandsConfig, ChaosConfig)}


def to_json(cfg) -> str:
    """A canonical JSON text of a config (sorted keys), used for hashing and sidecars."""
    return json.dumps(to_dict(cfg), sort_keys=True, separators=(",", ":"))


def to_dict(cfg) -> dict:
    """A config as plain JSON-ready data, with its class name."""
    d = {f.name: (to_dict(v) if dataclasses.is_dataclass(v) else
                  [to_dict(x) if dataclasses.is_dataclass(x) else x for x in v] if isinstance(v, tuple) else v)
         for f in dataclasses.fields(cfg) for v in [getattr(cfg, f.name)]}
    if hasattr(cfg, "key_dict"):
        d = {k: d[k] for k in cfg.key_dict()}
    d["__type__"] = type(cfg).__name__
    return d


def from_dict(d: dict):
    """The config :func:`to_dict` wrote (lists back to tuples), validated on construction.

    Raises:
        ValueError: not a config this version knows, naming the type or field.
    """
    if not isinstance(d, dict) or d.get("__type__") not in _TYPES:
        raise ValueError(f"not a stored config: __type__={d.get('__type__') if isinstance(d, dict) else d!r}; "
                         f"allowed one of {sorted(_TYPES)}")
    cls = _TYPES[d["__type__"]]
    names = {f.name for f in dataclasses.fields(cls)}
    extra = set(d) - names - {"__type__"}
    if extra:
        raise ValueError(f"{cls.__name__}: unknown field(s) {sorted(extra)}")

    def value(v):
        if isinstance(v, dict):
            return from_dict(v)
        if isinstance(v, list):
            return tuple(value(x) for x in v)
        return v

    return cls(**{k: value(v) for k, v in d.items() if k != "__type__"})
