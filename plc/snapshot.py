"""Snapshot and restore of a live object graph, in place: what a test harness archives and brings back.

A `Snapshot` records, for every mutable object reachable from the roots, its own state: an
instance's attribute dict, a list's, dict's, deque's or set's items, a bytearray's or a numpy
array's contents, a closure cell's value, a `random.Random`'s generator state. `restore` writes
each of them back into the SAME object. Identity matters: the scan's compiled accessors are
closures over the memory's bytearrays, and a link holds a bound method of the line, so a deep
copy (which copies the bytearray but keeps the closure) would leave the copy writing into the
original. Restoring in place keeps every such reference right; an object made after the
snapshot is simply no longer reachable once its referrers hold their old state again.

Each record is shallow (the state of one object, naming its children by identity), so the whole
is a state dict per object. An object with its own state outside Python (an FMU's C memory)
takes part through two methods: `snapshot_state() -> state` and `restore_state(state)`; it is
not walked. Objects that do not change during a run (a tag table, a loaded program, a cache of
deterministic tables) are named in `skip` and left alone, which also keeps a snapshot small.

What cannot be captured is refused with a `SnapshotError` naming it: a generator, a coroutine,
an open file (e.g. a trace being written to disk: the harness keeps its trace in memory).
"""
from __future__ import annotations

import collections
import enum
import gc
import io
import random
import types
from collections.abc import Iterable
from typing import Any

import numpy as np

_ATOMIC = (type(None), bool, int, float, complex, str, bytes, range, type, types.ModuleType,
           types.BuiltinFunctionType, types.CodeType, frozenset, memoryview, type(Ellipsis))
"""Immutable (or not ours to capture): never recorded, never walked into."""


class SnapshotError(TypeError):
    """Part of the graph cannot be snapshot; the message names its type and where it was reached."""


class Snapshot:
    """The state of every mutable object reachable from the roots when it was taken."""

    def __init__(self, records: list[tuple[Any, str, Any]]) -> None:
        self._records = records

    @property
    def objects(self) -> int:
        """How many objects it holds the state of."""
        return len(self._records)


def take(roots: Iterable[Any], skip: Iterable[Any] = ()) -> Snapshot:
    """Record the state of everything reachable from `roots` except the objects in `skip`."""
    # Thousands of small records and no cycles among them: the cyclic collector, run on the
    # allocation count, would walk the whole heap several times over for nothing.
    enabled = gc.isenabled()
    gc.disable()
    try:
        return _take(list(roots), skip)
    finally:
        if enabled:
            gc.enable()


def _take(roots: list[Any], skip: Iterable[Any]) -> Snapshot:
    seen = {id(o) for o in skip}
    records: list[tuple[Any, str, Any]] = []
    stack = list(roots)
    kinds = _KINDS
    while stack:
        obj = stack.pop()
        cls = type(obj)
        kind = kinds.get(cls) or _learn(cls)
        if kind == "atomic" or id(obj) in seen:
            continue
        seen.add(id(obj))
        if kind == "object":
            attrs = getattr(obj, "__dict__", None)
            slots = {n: getattr(obj, n) for n in _SLOTS[cls] if hasattr(obj, n)}
            records.append((obj, kind, (None if attrs is None else dict(attrs), slots)))
            if attrs:
                stack.extend(attrs.values())
            stack.extend(slots.values())
        elif kind == "cell":
            try:
                value = obj.cell_contents
            except ValueError:          # an empty cell (a name not yet bound)
                continue
            records.append((obj, kind, value))
            stack.append(value)
        elif kind == "list" or kind == "deque":
            records.append((obj, kind, list(obj)))
            stack.extend(obj)
        elif kind == "dict":
            records.append((obj, kind, dict(obj)))
            stack.extend(obj.values())
            stack.extend(obj)
        elif kind == "tuple":
            stack.extend(obj)
        elif kind == "function":
            stack.extend(obj.__closure__ or ())
        elif kind == "method":
            stack.append(obj.__self__)
        elif kind == "set":
            records.append((obj, kind, set(obj)))
            stack.extend(obj)
        elif kind == "bytearray":
            records.append((obj, kind, bytes(obj)))
        elif kind == "ndarray":
            if obj.dtype.hasobject:
                raise SnapshotError(f"{_path_to(roots, skip, obj)}: a numpy array of Python objects cannot be snapshot")
            if obj.flags.writeable:
                records.append((obj, kind, obj.copy()))
        elif kind == "custom":
            records.append((obj, kind, obj.snapshot_state()))
        elif kind == "random":
            records.append((obj, kind, obj.getstate()))
        elif kind != "skip":
            raise SnapshotError(f"{_path_to(roots, skip, obj)}: {kind}")
    return Snapshot(records)


def _path_to(roots: list[Any], skip: Iterable[Any], target: Any) -> str:
    """Where `target` hangs in the graph (``Session.cpu.program...``), for a refusal's message: walked
    again with names, since the fast walk keeps none."""
    seen = {id(o) for o in skip}
    stack = [(r, type(r).__name__) for r in roots]
    while stack:
        obj, path = stack.pop()
        if obj is target:
            return path
        kind = _KINDS.get(type(obj)) or _learn(type(obj))
        if kind in ("atomic", "skip", "custom") or id(obj) in seen:
            continue
        seen.add(id(obj))
        if kind == "object":
            items = {**getattr(obj, "__dict__", {}), **{n: getattr(obj, n) for n in _SLOTS[type(obj)] if hasattr(obj, n)}}
            stack += [(v, f"{path}.{n}") for n, v in items.items()]
        elif kind in ("list", "deque", "tuple", "set"):
            stack += [(v, f"{path}[{i}]") for i, v in enumerate(obj)]
        elif kind == "dict":
            stack += [(v, f"{path}[{k!r}]") for k, v in obj.items()]
        elif kind == "function":
            stack += [(c, f"{path}.<closure of {obj.__qualname__}>") for c in obj.__closure__ or ()]
        elif kind == "method":
            stack.append((obj.__self__, path))
        elif kind == "cell":
            try:
                stack.append((obj.cell_contents, path))
            except ValueError:
                pass
    return type(target).__qualname__


def restore(snapshot: Snapshot) -> None:
    """Put every recorded object back into the state it had when the snapshot was taken."""
    for obj, kind, state in snapshot._records:
        if kind == "object":
            attrs, slots = state
            if attrs is not None:
                obj.__dict__.clear()
                obj.__dict__.update(attrs)
            for name, value in slots.items():
                object.__setattr__(obj, name, value)
        elif kind in ("list", "bytearray"):
            obj[:] = state
        elif kind in ("dict", "set"):
            obj.clear()
            obj.update(state)
        elif kind == "deque":
            obj.clear()
            obj.extend(state)
        elif kind == "ndarray":
            obj[...] = state
        elif kind == "cell":
            obj.cell_contents = state
        elif kind == "random":
            obj.setstate(state)
        elif kind == "custom":
            obj.restore_state(state)


_KINDS: dict[type, str] = {}
"""How each type is captured, worked out once per type (the walk visits thousands of objects)."""
_SLOTS: dict[type, tuple[str, ...]] = {}


def _learn(cls: type) -> str:
    kind = _KINDS[cls] = _kind_of(cls)
    return kind


def _kind_of(cls: type) -> str:
    """The capture kind of a type; anything else is the text of the refusal."""
    if issubclass(cls, _ATOMIC):
        return "atomic"
    if hasattr(cls, "snapshot_state") and hasattr(cls, "restore_state"):
        return "custom"
    for base, kind in ((random.Random, "random"), (np.ndarray, "ndarray"), (bytearray, "bytearray"),
                       (tuple, "tuple"), (list, "list"), (collections.deque, "deque"), (dict, "dict"),
                       (set, "set"), (types.FunctionType, "function"), (types.CellType, "cell"),
                       (types.MethodType, "method"), (np.generic, "skip"), (enum.Enum, "skip")):
        if issubclass(cls, base):
            return kind
    if issubclass(cls, (types.GeneratorType, types.CoroutineType, types.AsyncGeneratorType)):
        return f"a {cls.__name__} holds a suspended frame and cannot be snapshot"
    if issubclass(cls, io.IOBase):
        return f"an open file ({cls.__name__}) cannot be snapshot"
    if cls.__module__.split(".")[0] in ("numba", "threading", "_thread"):
        return "skip"               # compiled kernels and locks: no state of the run
    slots = _SLOTS[cls] = _slot_names(cls)
    if not cls.__dictoffset__ and not slots:
        if cls.__module__ == "builtins":
            return "skip"           # a builtin value without state we could set
        return (f"a {cls.__qualname__} keeps its state outside Python; "
                "give it snapshot_state()/restore_state()")
    return "object"


def _slot_names(cls: type) -> tuple[str, ...]:
    names: list[str] = []
    for klass in cls.__mro__:
        for n in klass.__dict__.get("__slots__", ()):
            if n not in ("__dict__", "__weakref__"):
                names.append(n)
    return tuple(names)
