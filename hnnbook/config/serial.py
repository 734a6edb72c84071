"""Configs as JSON: the canonical text a key hashes and a sidecar stores, and back."""

from __future__ import annotations

import dataclasses
import json

from hnnbook.config import data, protocol

#: Every config class the two modules define, by name: what a stored ``__type__`` may name (a new
#: config class is stored and read back with no list edited).
_TYPES = {c.__name__: c for m in (data, protocol) for c in vars(m).values()
          if isinstance(c, type) and dataclasses.is_dataclass(c) and c.__module__ == m.__name__}


def to_json(cfg) -> str:
    """A canonical JSON text of a config (sorted keys), used for hashing and sidecars."""
    return json.dumps(to_dict(cfg), sort_keys=True, separators=(",", ":"))


def to_dict(cfg) -> dict:
    """A config as plain JSON-ready data, with its class name."""
    items = cfg.key_dict() if hasattr(cfg, "key_dict") else {f.name: getattr(cfg, f.name)
                                                              for f in dataclasses.fields(cfg)}
    d = {k: (to_dict(v) if dataclasses.is_dataclass(v) else
             [to_dict(x) if dataclasses.is_dataclass(x) else x for x in v] if isinstance(v, tuple) else v)
         for k, v in items.items()}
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

    def value(v):
        if isinstance(v, dict):
            return from_dict(v)
        if isinstance(v, list):
            return tuple(value(x) for x in v)
        return v

    kwargs = {k: value(v) for k, v in d.items() if k != "__type__"}
    if hasattr(cls, "from_key_dict"):  # a config whose stored form is not its fields (DataConfig's flat settings)
        return cls.from_key_dict(kwargs)
    extra = set(kwargs) - {f.name for f in dataclasses.fields(cls)}
    if extra:
        raise ValueError(f"{cls.__name__}: unknown field(s) {sorted(extra)}")
    return cls(**kwargs)
