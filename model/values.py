"""The model's dataclasses, with their methods written once here rather than compiled per class.

``dataclasses.dataclass`` writes each class's ``__init__``, ``__repr__``, ``__eq__``,
``__hash__`` and, for a frozen class, ``__setattr__`` and ``__delattr__`` as source text and
compiles it as the module loads: about 0.27 ms a method here, 1.6 ms a frozen class, 26 to 52 ms
for the 31 classes a render loads before its first work, a tenth of its start-up
(docs/benchmarks.md). The methods below do the same over a table of the class's fields. Python
compiles them once, with this file, into its bytecode cache; a class gets closures over its
table, which cost no compiling.

- ``@value`` is ``@dataclass(frozen=True)``; ``@value(frozen=False)`` is ``@dataclass``.
- ``@holder`` is ``@dataclass(eq=False, repr=False)``, for the objects that hold arrays: arrays
  compare element by element, so ``==`` of two holders could only raise, and nothing prints
  one. ``@holder(frozen=True)`` freezes one.

A class made here is a dataclass to ``dataclasses`` (``fields``, ``replace``, ``asdict``,
``is_dataclass``). ``tests/test_values.py`` holds it to ``dataclasses.dataclass``, the
specification, on generated classes and calls: signature, docstring, ``__match_args__``, the
fields an instance gets, repr, equality, hash, what may be assigned or deleted, copies, and the
``TypeError`` of a call with wrong arguments, word for word but for the name of the function
(``Camera.__init__()`` where the compiled one says ``__create_fn__.<locals>.__init__()``).
``__dataclass_params__`` records what ``dataclasses`` itself generated: nothing.

A field option or class method these methods do not implement (``init=False``, ``kw_only``,
``repr=False``, ``compare=False``, ``hash=``, ``InitVar``, ``ClassVar``, a class's own
``__init__``, ``__repr__``, ``__eq__``, ``__hash__``, ``__setattr__`` or ``__delattr__``) is
refused when the class is made.
"""

from __future__ import annotations

import _thread
import dataclasses
import inspect
from dataclasses import MISSING, FrozenInstanceError

__all__ = ["value", "holder"]

# The methods each kind of class gets; each is refused in a class's own body.
_METHODS = ("__init__", "__repr__", "__eq__", "__hash__", "__setattr__", "__delattr__")


class _Factory:
    """The default shown for a field a factory fills, as in the compiled ``__init__``'s signature."""

    def __repr__(self):
        return "<factory>"


_FACTORY = _Factory()
_UNSET = object()   # an argument not given


def value(cls=None, /, *, frozen: bool = True):
    """``@dataclass(frozen=True)``: ``__init__``, ``__repr__``, ``__eq__``, and ``__hash__``
    with the frozen ``__setattr__``/``__delattr__``; ``@value(frozen=False)`` is ``@dataclass``."""
    if cls is None:
        return lambda cls: _make(cls, frozen=frozen, compared=True)
    return _make(cls, frozen=frozen, compared=True)


def holder(cls=None, /, *, frozen: bool = False):
    """``@dataclass(eq=False, repr=False)``: ``__init__`` only; ``@holder(frozen=True)`` freezes it."""
    if cls is None:
        return lambda cls: _make(cls, frozen=frozen, compared=False)
    return _make(cls, frozen=frozen, compared=False)


def _make(cls, *, frozen: bool, compared: bool):
    """``cls`` made a dataclass by ``dataclasses`` (its fields), then given the methods here."""
    own = [name for name in _METHODS if name in cls.__dict__ and not (name == "__hash__" and cls.__hash__ is None)]
    if own:
        raise TypeError(f"{cls.__qualname__}: a value class's {own[0]} is written in model/values.py, "
                        "not in the class")
    documented = bool(cls.__dict__.get("__doc__"))
    cls = dataclasses.dataclass(cls, init=False, repr=False, eq=False)   # the fields; no methods
    fields = dataclasses.fields(cls)
    _check(cls, fields)

    names = tuple(f.name for f in fields)
    cls.__signature__ = _Signature(fields)
    _set(cls, _init(cls, fields, frozen))
    if compared:
        _set(cls, _repr(names))
        _set(cls, _eq(names))
        cls.__hash__ = _hash(names) if frozen else None   # as dataclass: a mutable value is unhashable
    if frozen:
        _set(cls, _setattr(cls, names))
        _set(cls, _delattr(cls, names))
    if not documented:
        cls.__doc__ = cls.__name__ + str(cls.__signature__).replace(" -> None", "")
    return cls


def _check(cls, fields):
    """Refuse what the methods here do not implement, naming the class and the field."""
    if len(fields) != len(cls.__dataclass_fields__):
        extra = sorted(set(cls.__dataclass_fields__) - {f.name for f in fields})
        raise TypeError(f"{cls.__qualname__}.{extra[0]}: a value class has no ClassVar or InitVar fields")
    defaulted = False
    for f in fields:
        if not f.init or f.kw_only or not f.repr or not f.compare or f.hash is not None:
            raise TypeError(f"{cls.__qualname__}.{f.name}: a value class's fields take only a default "
                            "or a default_factory (and metadata)")
        if f.default is not MISSING or f.default_factory is not MISSING:
            defaulted = True
        elif defaulted:
            raise TypeError(f"non-default argument {f.name!r} follows default argument")


class _Signature:
    """A class's ``__signature__``, as ``inspect.signature`` gives the compiled ``__init__``'s.

    It is made when first asked for (by ``inspect``, ``help``, a class without a docstring):
    its 230-odd parameters would be a fifth of the classes' making, and a call never needs it.
    """

    def __init__(self, fields):
        self.fields, self.made = fields, None

    def __get__(self, instance, owner):
        if self.made is None:
            kind = inspect.Parameter.POSITIONAL_OR_KEYWORD
            self.made = inspect.Signature(
                [inspect.Parameter(f.name, kind, annotation=f.type, default=_default_shown(f)) for f in self.fields],
                return_annotation=None)
        return self.made


def _default_shown(f):
    if f.default_factory is not MISSING:
        return _FACTORY
    return inspect.Parameter.empty if f.default is MISSING else f.default


def _set(cls, method):
    method.__qualname__ = f"{cls.__qualname__}.{method.__name__}"
    method.__module__ = cls.__module__
    setattr(cls, method.__name__, method)


def _init(cls, fields, frozen: bool):
    names = tuple(f.name for f in fields)
    count = len(names)
    # Each field's default, a factory to call, or MISSING (the argument is required).
    defaults = tuple(f.default_factory if f.default_factory is not MISSING else f.default for f in fields)
    factory = tuple(f.default_factory is not MISSING for f in fields)
    position = {name: i for i, name in enumerate(names)}
    required = sum(default is MISSING for default in defaults)
    assign = object.__setattr__ if frozen else setattr   # a frozen class's fields are set past its __setattr__
    post_init = hasattr(cls, "__post_init__")
    call = f"{cls.__qualname__}.__init__()"

    def bind(args, kwargs):
        """The arguments in field order, defaults filled in, or Python's TypeError for a compiled
        ``__init__(self, <the fields>)`` given these (in the order Python checks)."""
        values = [_UNSET] * count
        given = min(len(args), count)
        values[:given] = args[:given]
        for name, arg in kwargs.items():
            i = position.get(name)
            if i is None:
                raise TypeError(f"{call} got an unexpected keyword argument {name!r}")
            if values[i] is not _UNSET:
                raise TypeError(f"{call} got multiple values for argument {name!r}")
            values[i] = arg
        if len(args) > count:
            takes = f"from {1 + required} to {1 + count}" if required < count else f"{1 + count}"
            raise TypeError(f"{call} takes {takes} positional argument{'s' * (count > 0)} "
                            f"but {1 + len(args)} were given")
        missing = [repr(names[i]) for i in range(count) if values[i] is _UNSET and defaults[i] is MISSING]
        if missing:
            listed = (missing[0] if len(missing) == 1 else " and ".join(missing) if len(missing) == 2
                      else ", ".join(missing[:-1]) + ", and " + missing[-1])
            raise TypeError(f"{call} missing {len(missing)} required positional "
                            f"argument{'s' * (len(missing) > 1)}: {listed}")
        return [(defaults[i]() if factory[i] else defaults[i]) if arg is _UNSET else arg
                for i, arg in enumerate(values)]

    def __init__(self, /, *args, **kwargs):
        if kwargs or len(args) != count:
            args = bind(args, kwargs)
        for name, arg in zip(names, args):
            assign(self, name, arg)
        if post_init:
            self.__post_init__()

    return __init__


def _repr(names):
    running = set()   # (instance, thread) pairs being printed: a cycle prints as "..."

    def __repr__(self):
        key = id(self), _thread.get_ident()
        if key in running:
            return "..."
        running.add(key)
        try:
            return self.__class__.__qualname__ + "(" + ", ".join(
                f"{name}={getattr(self, name)!r}" for name in names) + ")"
        finally:
            running.discard(key)

    return __repr__


def _eq(names):
    def __eq__(self, other):
        if other.__class__ is self.__class__:
            return tuple(getattr(self, name) for name in names) == tuple(getattr(other, name) for name in names)
        return NotImplemented

    return __eq__


def _hash(names):
    def __hash__(self):
        return hash(tuple(getattr(self, name) for name in names))

    return __hash__


def _setattr(cls, names):
    def __setattr__(self, name, value):
        if type(self) is cls or name in names:
            raise FrozenInstanceError(f"cannot assign to field {name!r}")
        super(cls, self).__setattr__(name, value)

    return __setattr__


def _delattr(cls, names):
    def __delattr__(self, name):
        if type(self) is cls or name in names:
            raise FrozenInstanceError(f"cannot delete field {name!r}")
        super(cls, self).__delattr__(name)

    return __delattr__
