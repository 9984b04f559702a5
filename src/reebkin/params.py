"""Stage parameters: frozen dataclasses whose fields carry their own schema.

Each stage defines one frozen dataclass of parameters. Its fields are made
with :func:`param`, which records the default, a description and the allowed
range. The config schema (``workflow/schemas/config.schema.yaml``) and
``config/README.md`` are generated from these classes, so a default is
defined exactly once: here, in the stage's module.
"""

import dataclasses
import types
import typing

from .errors import ReebkinError

__all__ = ["param", "from_mapping", "key_where", "field_schema", "dataclass_schema"]


def param(default, description, *, minimum=None, maximum=None, exclusive_minimum=None,
          choices=None):
    """A dataclass field with its schema.

    Parameters
    ----------
    default : int, float, bool, str, tuple or None
        The default. Must be immutable (use tuples, not lists).
    description : str
        One sentence for the schema and config/README.md.
    minimum, maximum, exclusive_minimum : float, optional
        Allowed range of a number (or of each item of a tuple of numbers).
    choices : tuple of str, optional
        Allowed values of a string.

    Notes
    -----
    ``null`` is allowed exactly when the annotation admits None (``float | None``).

    Examples
    --------
    >>> import dataclasses
    >>> @dataclasses.dataclass(frozen=True)
    ... class P:
    ...     k: int = param(3, "How many.", minimum=0)
    >>> P().k
    3
    """
    if isinstance(default, (list, dict, set)):
        raise TypeError("param defaults must be immutable; use a tuple")
    meta = {"description": description, "minimum": minimum, "maximum": maximum,
            "exclusiveMinimum": exclusive_minimum, "enum": choices}
    return dataclasses.field(default=default, metadata={"schema": meta})


_JSON_TYPES = {int: "integer", float: "number", bool: "boolean", str: "string"}


def field_schema(field):
    """JSON-schema fragment of one dataclass field made with :func:`param`."""
    meta = field.metadata["schema"]
    if isinstance(field.type, str):
        raise TypeError(f"field {field.name}: use real annotations, not strings")
    schema = _type_schema(field.type, meta)
    schema["description"] = meta["description"]
    default = field.default
    schema["default"] = list(default) if isinstance(default, tuple) else default
    if _is_optional(field.type):
        schema["type"] = [schema["type"], "null"]
    return schema


def _is_optional(tp):
    return (typing.get_origin(tp) in (typing.Union, types.UnionType)
            and type(None) in typing.get_args(tp))


def _type_schema(tp, meta):
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        return _type_schema(args[0], meta)
    if origin is tuple:
        item = typing.get_args(tp)[0]
        return {"type": "array", "items": _type_schema(item, meta)}
    schema = {"type": _JSON_TYPES[tp]}
    for key in ("minimum", "maximum", "exclusiveMinimum", "enum"):
        if meta[key] is not None:
            schema[key] = list(meta[key]) if key == "enum" else meta[key]
    return schema


def dataclass_schema(cls):
    """JSON-schema object of a parameter dataclass; unknown keys rejected."""
    fields = dataclasses.fields(cls)
    return {
        "type": "object",
        "description": (cls.__doc__ or "").strip().splitlines()[0],
        "additionalProperties": False,
        "properties": {f.name: field_schema(f) for f in fields},
        "default": {},
    }


def from_mapping(cls, mapping, *, where):
    """Build `cls` from a mapping, rejecting unknown keys and bad values with a one-line error.

    Parameters
    ----------
    cls : dataclass type
    mapping : dict or None
        Config values; missing keys take the dataclass defaults.
    where : str
        What to name in an error, e.g. ``"config key 'hull'"``; a key is named inside its
        quotes (``config key 'hull.voxel_mm'``).

    Examples
    --------
    >>> import dataclasses
    >>> @dataclasses.dataclass(frozen=True)
    ... class P:
    ...     k: tuple[int, ...] = param((1, 2), "Some.")
    >>> from_mapping(P, {"k": [3]}, where="x").k
    (3,)
    >>> from_mapping(P, {"k": "3"}, where="config key 'p'")
    Traceback (most recent call last):
    ...
    reebkin.errors.ReebkinError: config key 'p.k': '3' must be a list of integers
    """
    # Types, choices and bounds are checked here, for the workflow (reebkin.config.check_config)
    # and for a stage called on its own alike.
    mapping = dict(mapping or {})
    names = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(mapping) - set(names), key=str)
    if unknown:
        raise ReebkinError(f"{key_where(where, unknown[0])}: unknown key; allowed: "
                           f"{', '.join(sorted(names))}")
    values = {}
    for key, value in mapping.items():
        if isinstance(value, list):
            value = tuple(value)
        _check_type(names[key], value, key_where(where, key))
        _check_range(names[key], value, key_where(where, key))
        values[key] = value
    return cls(**values)


def key_where(where, key):
    """`where` naming one of its keys: ``config key 'hull'`` -> ``config key 'hull.voxel_mm'``.

    Examples
    --------
    >>> key_where("config key 'hull'", "voxel_mm")
    "config key 'hull.voxel_mm'"
    >>> key_where("--params", "voxel_mm")
    "--params key 'voxel_mm'"
    """
    if where.endswith("'"):
        return f"{where[:-1]}.{key}'"
    return f"{where} key '{key}'"


_TYPE_WORDS = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}
_ITEM_WORDS = {bool: "booleans", int: "integers", float: "numbers", str: "strings"}


def _is_instance(value, tp):
    if tp is bool:
        return isinstance(value, bool)
    if tp is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if tp is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    return isinstance(value, tp)


def _check_type(field, value, where):
    """The field's annotation, enforced: a wrong type fails here, not deep in a stage."""
    tp = field.type
    if _is_optional(tp):
        if value is None:
            return
        tp = next(a for a in typing.get_args(tp) if a is not type(None))
    if typing.get_origin(tp) is tuple:
        item = typing.get_args(tp)[0]
        if not isinstance(value, tuple) or not all(_is_instance(v, item) for v in value):
            raise ReebkinError(f"{where}: {_shown(value)} must be a list of {_ITEM_WORDS[item]}")
    elif not _is_instance(value, tp):
        null = " or null" if _is_optional(field.type) else ""
        raise ReebkinError(f"{where}: {_shown(value)} must be {_TYPE_WORDS[tp]}{null}")


def _shown(value):
    return repr(list(value) if isinstance(value, tuple) else value)


def _check_range(field, value, where):
    """The choices and bounds of a field, enforced here for callers that skip the schema."""
    meta = field.metadata.get("schema", {})
    for item in (value if isinstance(value, tuple) else (value,)):
        if item is None or isinstance(item, bool):
            continue
        bad = None
        if meta.get("enum") is not None and item not in meta["enum"]:
            bad = f"must be one of {list(meta['enum'])}"
        elif isinstance(item, (int, float)):
            if meta.get("minimum") is not None and item < meta["minimum"]:
                bad = f"must be >= {meta['minimum']}"
            elif meta.get("maximum") is not None and item > meta["maximum"]:
                bad = f"must be <= {meta['maximum']}"
            elif meta.get("exclusiveMinimum") is not None and item <= meta["exclusiveMinimum"]:
                bad = f"must be > {meta['exclusiveMinimum']}"
        if bad:
            raise ReebkinError(f"{where}: {item!r} {bad}")
