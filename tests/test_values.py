"""``model/values.py`` against ``dataclasses.dataclass``, its specification.

Each example makes one class twice from the same body, with the stdlib's decorator and with
ours, and compares what a user of the class can see: how it is made (or refused), its
signature, docstring and fields, and then, call by call, the instance or the ``TypeError``,
its repr, equality, hash, ``replace``, ``asdict``, copies, and what may be assigned or deleted.
"""

from __future__ import annotations

import copy
import dataclasses
import importlib
import inspect
import pickle
import pkgutil
from typing import ClassVar

import pytest
from hypothesis import given, settings, strategies as st

import gbump.model
from gbump.model.values import holder, value

# Our decorator and the stdlib's options it stands for.
KINDS = {
    "value": (value, dict(frozen=True)),
    "mutable value": (value(frozen=False), dict()),
    "holder": (holder, dict(eq=False, repr=False)),
    "frozen holder": (holder(frozen=True), dict(eq=False, repr=False, frozen=True)),
}
NAMES = ("a", "b", "c", "d")
LIST = [4]          # unhashable, and mutable: refused as a default
POOL = (0, 1, "x", (2, 3), None, LIST, 2.5)
# A field: its annotation and its default (MISSING: none; list: a default_factory).
FIELD = st.tuples(st.sampled_from(("int", "str", "tuple", "object")),
                  st.sampled_from((dataclasses.MISSING, list, *POOL)))
BODY = st.dictionaries(st.sampled_from(NAMES), FIELD, max_size=4)
CALL = st.tuples(st.lists(st.sampled_from(POOL), max_size=6),
                 st.dictionaries(st.sampled_from((*NAMES, "zz")), st.sampled_from(POOL), max_size=3))


def _outcome(make):
    """``make()``, or the type and text of what it raised, the function's name left out."""
    try:
        return make()
    except (TypeError, ValueError, AttributeError) as error:
        return type(error).__name__, str(error).split("() ", 1)[-1]


def _class(decorate, body, base, documented, calls):
    namespace = {"__annotations__": {name: kind for name, (kind, _) in body.items()}, "__module__": __name__}
    for name, (_, default) in body.items():
        if default is list:
            namespace[name] = dataclasses.field(default_factory=list)
        elif default is not dataclasses.MISSING:
            namespace[name] = default
    if documented:
        namespace["__doc__"] = "A made class."
    if calls is not None:
        namespace["__post_init__"] = lambda self: calls.append(type(self).__name__)
    return _outcome(lambda: decorate(type("Made", (base,) if base else (), namespace)))


def _twins(kind, body, base_body, documented):
    """(stdlib class, ours, their __post_init__ logs), or the refusal of each."""
    ours_decorate, options = KINDS[kind]
    made = []
    for decorate in (lambda cls: dataclasses.dataclass(cls, **options), ours_decorate):
        calls = []
        base = None
        if base_body is not None:
            base = _class(decorate, base_body, None, True, None)
            if not isinstance(base, type):
                made.append((base, calls))
                continue
        made.append((_class(decorate, body, base, documented, calls), calls))
    return made


def _fields(obj):
    return {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}


def _same_instances(std, ours, body):
    """Same field values: the same objects, but a factory's, which each instance gets anew."""
    mine, theirs = _fields(ours), _fields(std)
    assert mine.keys() == theirs.keys()
    for name in mine:
        if body.get(name, (None, None))[1] is list and mine[name] == []:
            assert type(mine[name]) is type(theirs[name]) and mine[name] is not theirs[name]
        else:
            assert mine[name] is theirs[name]


def _assign(obj, name, delete=False):
    return _outcome(lambda: (delattr(obj, name) if delete else setattr(obj, name, "new"), "done")[1])


def _compare_instances(kind, std, ours, std_other, ours_other, body):
    _same_instances(std, ours, body)
    if KINDS[kind][1].get("repr", True):
        assert repr(ours) == repr(std)
    assert (ours == copy.copy(ours)) == (std == copy.copy(std))
    assert (ours == ours_other) == (std == std_other)
    assert (ours == object()) == (std == object())
    hashes = _outcome(lambda: hash(std)), _outcome(lambda: hash(ours))
    if kind == "value" or not isinstance(hashes[0], int):
        assert hashes[1] == hashes[0]   # the same hash of the same fields, or the same refusal
    else:
        assert isinstance(hashes[1], int)   # a holder's: the object's own
    assert _outcome(lambda: dataclasses.asdict(ours)) == _outcome(lambda: dataclasses.asdict(std))
    assert _fields(copy.deepcopy(ours)) == _fields(copy.deepcopy(std))
    if body:
        first = next(iter(_fields(ours)))
        _same_instances(dataclasses.replace(std, **{first: "r"}), dataclasses.replace(ours, **{first: "r"}), body)
    ours, std = copy.copy(ours), copy.copy(std)   # the others compare with the instances as made
    for name in (*_fields(ours), "other"):
        assert _assign(ours, name) == _assign(std, name)
        assert _assign(ours, name, delete=True) == _assign(std, name, delete=True)


@settings(max_examples=300, deadline=None)
@given(kind=st.sampled_from(tuple(KINDS)), body=BODY, base_body=st.none() | BODY, documented=st.booleans(),
       calls=st.lists(CALL, min_size=1, max_size=3))
def test_classes_and_calls_match_dataclass(kind, body, base_body, documented, calls):
    (std, std_log), (ours, ours_log) = _twins(kind, body, base_body, documented)
    if not isinstance(std, type):
        assert ours == std   # refused alike
        return
    assert isinstance(ours, type)
    assert str(inspect.signature(ours)) == str(inspect.signature(std))
    assert ours.__doc__ == std.__doc__
    assert ours.__match_args__ == std.__match_args__
    describe = lambda cls: [(f.name, f.type, f.default, f.default_factory) for f in dataclasses.fields(cls)]
    assert describe(ours) == describe(std)
    assert (ours.__hash__ is None) == (std.__hash__ is None)
    made = []
    for args, kwargs in calls:
        std_obj = _outcome(lambda: std(*args, **kwargs))
        ours_obj = _outcome(lambda: ours(*args, **kwargs))
        assert isinstance(ours_obj, ours) == isinstance(std_obj, std)
        if not isinstance(std_obj, std):
            assert ours_obj == std_obj   # the same TypeError, word for word
            continue
        made.append((std_obj, ours_obj))
    assert ours_log == std_log           # __post_init__ ran as often
    every = {**(base_body or {}), **body}   # the fields with the base's first
    for (std_obj, ours_obj), (std_other, ours_other) in zip(made, made[1:] + made[:1]):
        _compare_instances(kind, std_obj, ours_obj, std_other, ours_other, every)


def test_an_undecorated_subclass_may_set_what_is_not_a_field():
    for decorate in (dataclasses.dataclass(frozen=True), value):
        cls = decorate(type("Made", (), {"__annotations__": {"a": "int"}, "__module__": __name__}))
        sub = type("Sub", (cls,), {})(1)
        sub.extra = 2
        with pytest.raises(dataclasses.FrozenInstanceError, match="cannot assign to field 'a'"):
            sub.a = 3
        assert (sub.a, sub.extra) == (1, 2)


def test_a_subclass_instance_is_not_equal_to_its_base_instance():
    found = []
    for decorate in (dataclasses.dataclass(frozen=True), value):
        cls = decorate(type("Made", (), {"__annotations__": {"a": "int"}, "__module__": __name__}))
        sub = type("Sub", (cls,), {})
        found.append((cls(1) == sub(1), sub(1) == cls(1), sub(1) == sub(1)))
    assert found[1] == found[0] == (False, False, True)


def test_a_value_that_holds_itself_prints_as_dataclass_prints_it():
    printed = []
    for decorate in (dataclasses.dataclass, value(frozen=False)):
        cls = decorate(type("Loop", (), {"__annotations__": {"a": "object"}, "__module__": __name__}))
        loop = cls(None)
        loop.a = loop
        printed.append(repr(loop))
    assert printed[0] == printed[1] == "Loop(a=...)"


@pytest.mark.parametrize("body, refused", [
    ({"a": dataclasses.field(default=1, init=False)}, "Made.a"),
    ({"a": dataclasses.field(default=1, kw_only=True)}, "Made.a"),
    ({"a": dataclasses.field(default=1, repr=False)}, "Made.a"),
    ({"a": dataclasses.field(default=1, compare=False)}, "Made.a"),
    ({"a": dataclasses.field(default=1, hash=True)}, "Made.a"),
    ({"__eq__": lambda self, other: True}, "__eq__"),
    ({"__repr__": lambda self: ""}, "__repr__"),
    ({"__init__": lambda self: None}, "__init__"),
    ({"__setattr__": lambda self, name, value: None}, "__setattr__"),
])
def test_what_the_methods_do_not_implement_is_refused_by_name(body, refused):
    namespace = {"__annotations__": {"a": "int"}, "__module__": __name__, **body}
    with pytest.raises(TypeError, match=refused):
        value(type("Made", (), namespace))


def test_class_and_init_pseudo_fields_are_refused_by_name():
    for annotation in (ClassVar[int], dataclasses.InitVar(int)):
        namespace = {"__annotations__": {"a": "int", "b": annotation}, "__module__": __name__}
        with pytest.raises(TypeError, match=r"Made\.b"):
            value(type("Made", (), namespace))


def test_the_model_classes_pickle_and_compare():
    from gbump.model.config import EngineConfig
    from gbump.model.scene.description import load_scene

    scene = load_scene("bench-torus")
    for obj in (EngineConfig(n_lights=2), scene.camera, scene.lights[0], scene.objects[0].material):
        again = pickle.loads(pickle.dumps(obj))
        assert again == obj and hash(again) == hash(obj) and repr(again) == repr(obj)
    assert repr(pickle.loads(pickle.dumps(scene))) == repr(scene)   # its transforms are arrays: no ==


def test_every_dataclass_of_the_model_is_made_here():
    """The model's classes load with every command: a compiled dataclass among them costs start-up."""
    compiled = []
    for info in pkgutil.walk_packages(gbump.model.__path__, "gbump.model."):
        module = importlib.import_module(info.name)
        for obj in vars(module).values():
            made = isinstance(obj, type) and "__dataclass_fields__" in vars(obj)   # not a subclass of one
            if made and obj.__module__ == module.__name__ and "__signature__" not in vars(obj):
                compiled.append(f"{module.__name__}.{obj.__qualname__}")
    assert not compiled
