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
    seen = {id(o) for o in skip}
    records: list[tuple[Any, str, Any]] = []
    stack: list[tuple[Any, str]] = [(r, type(r).__name__) for r in roots]
    while stack:
        obj, path = stack.pop()
        if isinstance(obj, _ATOMIC) or id(obj) in seen:
            continue
        seen.add(id(obj))
        kind, state, children = _capture(obj, path)
        if kind:
            records.append((obj, kind, state))
        stack.extend(children)
    return Snapshot(records)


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


def _capture(obj: Any, path: str) -> tuple[str | None, Any, list[tuple[Any, str]]]:
    """(kind, state, children to walk) of one object."""
    cls = type(obj)
    kind = _KINDS.get(cls)
    if kind is None:
        kind = _KINDS[cls] = _kind_of(cls)
    if kind == "object":
        attrs = getattr(obj, "__dict__", None)
        slots = _SLOTS[cls]
        slot_state = {n: getattr(obj, n) for n in slots if hasattr(obj, n)}
        children = [(v, path) for v in (attrs or {}).values()] + [(v, path) for v in slot_state.values()]
        return "object", (None if attrs is None else dict(attrs), slot_state), children
    if kind == "cell":
        try:
            value = obj.cell_contents
        except ValueError:          # an empty cell (a name not yet bound)
            return None, None, []
        return "cell", value, [(value, path)]
    if kind == "list" or kind == "deque":
        return kind, list(obj), [(v, path) for v in obj]
    if kind == "dict":
        return "dict", dict(obj), [(v, path) for v in obj.values()] + [(k, path) for k in obj]
    if kind == "tuple":
        return None, None, [(v, path) for v in obj]
    if kind == "function":
        return None, None, [(c, f"{path}.<closure {obj.__qualname__}>") for c in obj.__closure__ or ()]
    if kind == "method":
        return None, None, [(obj.__self__, path)]
    if kind == "custom":
        return "custom", obj.snapshot_state(), []
    if kind == "random":
        return "random", obj.getstate(), []
    if kind == "ndarray":
        if obj.dtype.hasobject:
            raise SnapshotError(f"{path}: a numpy array of Python objects cannot be snapshot")
        return ("ndarray", obj.copy(), []) if obj.flags.writeable else (None, None, [])
    if kind == "bytearray":
        return "bytearray", bytes(obj), []
    if kind == "set":
        return "set", set(obj), [(v, path) for v in obj]
    if kind == "skip":
        return None, None, []
    raise SnapshotError(f"{path}: {kind}")


_KINDS: dict[type, str] = {}
"""How each type is captured, worked out once per type (the walk visits thousands of objects)."""
_SLOTS: dict[type, tuple[str, ...]] = {}


def _kind_of(cls: type) -> str:
    """The capture kind of a type; anything else is the text of the refusal."""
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
