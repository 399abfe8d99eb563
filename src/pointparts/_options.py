"""Method options declared once, and the registry of methods.

Every method's parameters are the fields of one frozen dataclass (a subclass of
:class:`MethodOptions`), each declared with :func:`option`: its default, its constraint
(:class:`Interval`, :class:`OneOf`, :class:`Boolean`) and one line of help. That one
declaration validates the values (``__post_init__``), parses them from the command line
(:meth:`MethodOptions.parse`), makes the CLI flags and the README's parameter tables, and
gives ``PartDecomposer`` its nested ``method__<name>`` parameters. A method registers itself
with :func:`register_method`; :data:`METHODS` maps its name to a :class:`Method`.
"""

from __future__ import annotations

import dataclasses
import importlib
import sys
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar

import numpy as np

from .errors import InvalidInputError

__all__ = ["METHODS", "NORMALS_POLICIES", "Boolean", "Interval", "LazyRun", "Method", "MethodOptions",
           "OneOf", "lazy_exports", "option", "register_method", "resolve_method"]

_TRUE = ("true", "yes", "on", "1")
_FALSE = ("false", "no", "off", "0")


@dataclass(frozen=True)
class Interval:
    """A number of ``kind`` (int or float) in [low, high] (either end open when None), or None if allowed."""

    kind: type
    low: float | None = None
    high: float | None = None
    allow_none: bool = False

    def check(self, value: Any, name: str) -> None:
        """Raise InvalidInputError naming ``name`` unless ``value`` fits."""
        if value is None and self.allow_none:
            return
        number = (int, np.integer) if self.kind is int else (int, float, np.integer, np.floating)
        ok = isinstance(value, number) and not isinstance(value, (bool, np.bool_))
        if ok and self.kind is float:
            ok = bool(np.isfinite(value))
        if ok and self.low is not None:
            ok = value >= self.low
        if ok and self.high is not None:
            ok = value <= self.high
        if not ok:
            msg = f"{name} must be {self.describe()}, got {value!r}"
            raise InvalidInputError(msg)

    def describe(self) -> str:
        """The allowed values in words, e.g. ``an integer >= 3`` or ``a number in [0, 1]``."""
        what = "an integer" if self.kind is int else "a number"
        if self.low is not None and self.high is not None:
            text = f"{what} in [{self.low:g}, {self.high:g}]"
        elif self.low is not None:
            text = f"{what} >= {self.low:g}"
        elif self.high is not None:
            text = f"{what} <= {self.high:g}"
        else:
            text = what
        return text + (" or none" if self.allow_none else "")

    def parse(self, text: str, name: str) -> Any:
        """The value that ``text`` (from the command line) spells."""
        if self.allow_none and text.strip().lower() == "none":
            return None
        try:
            return self.kind(text) if self.kind is float else int(text)
        except ValueError:
            msg = f"{name} must be {self.describe()}, got {text!r}"
            raise InvalidInputError(msg) from None


@dataclass(frozen=True)
class OneOf:
    """One of a few values (strings)."""

    values: tuple[Any, ...]

    def check(self, value: Any, name: str) -> None:
        """Raise InvalidInputError naming ``name`` unless ``value`` is one of the values."""
        if not isinstance(value, str) or value not in self.values:
            msg = f"{name} must be {self.describe()}, got {value!r}"
            raise InvalidInputError(msg)

    def describe(self) -> str:
        """The allowed values, e.g. ``one of 'kway', 'binary'``."""
        return "one of " + ", ".join(repr(v) for v in self.values)

    def parse(self, text: str, name: str) -> Any:
        """``text`` itself (checked later)."""
        return text


@dataclass(frozen=True)
class Boolean:
    """True or False; on the command line exactly true/false, yes/no, on/off or 1/0."""

    def check(self, value: Any, name: str) -> None:
        """Raise InvalidInputError naming ``name`` unless ``value`` is a bool."""
        if not isinstance(value, (bool, np.bool_)):
            msg = f"{name} must be {self.describe()}, got {value!r}"
            raise InvalidInputError(msg)

    def describe(self) -> str:
        """``true or false``."""
        return "true or false"

    def parse(self, text: str, name: str) -> bool:
        """True or False from ``text``, strictly."""
        low = text.strip().lower()
        if low in _TRUE or low in _FALSE:
            return low in _TRUE
        msg = f"{name} must be true or false (yes/no, on/off, 1/0), got {text!r}"
        raise InvalidInputError(msg)


def option(default: Any, check: Interval | OneOf | Boolean, help: str, *, flag: str | None = None,
           symbol: str | None = None) -> Any:
    """Declare one field of a :class:`MethodOptions` dataclass.

    Parameters
    ----------
    default
        The default value.
    check : Interval, OneOf or Boolean
        The values it may take.
    help : str
        One line, shown by ``--help`` and in the README's tables.
    flag : str, optional
        A command-line flag of its own (``--delta``) besides ``--set METHOD.NAME=VALUE``.
    symbol : str, optional
        The paper's symbol for it (τ, κ, δ ...), shown in the docs.
    """
    return field(default=default, metadata={"check": check, "help": help, "flag": flag, "symbol": symbol})


@dataclass(frozen=True)
class MethodOptions:
    """Base of every method's options: frozen, validated once when made.

    Subclasses are frozen dataclasses whose fields are all declared with :func:`option`, and
    set ``method`` to the name they are registered under.
    """

    method: ClassVar[str] = ""
    renamed: ClassVar[dict[str, str]] = {}
    """Old option names and the names they became; accepted with a DeprecationWarning."""

    def __post_init__(self) -> None:
        for f in fields(self):
            f.metadata["check"].check(getattr(self, f.name), f"{self.method}.{f.name}")

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of the options, in declaration order."""
        return tuple(f.name for f in fields(cls))

    @classmethod
    def parse(cls, name: str, text: str) -> Any:
        """The value of option ``name`` spelled by ``text`` (command line)."""
        name = cls._current_name(name)
        by_name = {f.name: f for f in fields(cls)}
        if name not in by_name:
            msg = f"{cls.method} has no option {name!r}; its options: {', '.join(cls.field_names())}"
            raise InvalidInputError(msg)
        return by_name[name].metadata["check"].parse(text, f"{cls.method}.{name}")

    @classmethod
    def describe(cls) -> list[dict[str, Any]]:
        """One record per option: name, default, allowed values, help, flag, symbol."""
        return [dict(name=f.name, default=f.default, allowed=f.metadata["check"].describe(),
                     help=f.metadata["help"], flag=f.metadata["flag"], symbol=f.metadata["symbol"])
                for f in fields(cls)]

    @classmethod
    def markdown_table(cls) -> str:
        """The README's table of these options (generated: the README must match it)."""
        rows = ["| option | default | allowed | meaning |", "|---|---|---|---|"]
        for d in cls.describe():
            name = f"`{d['name']}`" + (f" ({d['symbol']})" if d["symbol"] else "")
            if d["flag"]:
                name += f", `{d['flag']}`"
            rows.append(f"| {name} | `{d['default']!r}` | {d['allowed']} | {d['help']} |")
        return "\n".join(rows)

    def get_params(self, deep: bool = True) -> dict[str, Any]:
        """The options as a dict (scikit-learn's convention)."""
        return {name: getattr(self, name) for name in self.field_names()}

    def replace(self, **changes: Any) -> MethodOptions:
        """A copy with some options changed (validated); old names are translated with a warning."""
        changes = {self._current_name(name): value for name, value in changes.items()}
        unknown = sorted(set(changes) - set(self.field_names()))
        if unknown:
            msg = f"{self.method} has no option {unknown[0]!r}; its options: {', '.join(self.field_names())}"
            raise InvalidInputError(msg)
        return dataclasses.replace(self, **changes)

    @classmethod
    def _current_name(cls, name: str) -> str:
        if name in cls.renamed:
            msg = f"{cls.method} option {name!r} is now {cls.renamed[name]!r}; the old name goes in 0.3"
            warnings.warn(msg, DeprecationWarning, stacklevel=4)
            return cls.renamed[name]
        return name

    def __sklearn_clone__(self) -> MethodOptions:
        return self  # immutable: a clone may share it


@dataclass(frozen=True)
class Method:
    """A registered method.

    Attributes
    ----------
    name : str
    options : type[MethodOptions]
    run : callable
        ``run(points, normals, options, *, n_parts, max_depth, boundary, rng, n_jobs, colors,
        stage, viewpoint)`` on valid input in the unit frame (points (n, 3), unit normals (n, 3),
        colours (n, 3) in [0, 1] or None, the sensor position of every point (n, 3) or None);
        returns a
        ``Decomposition`` or raises ``NotClosedError`` when the method does not apply.
    summary : str
        One line for ``--help``.
    estimates_normals : bool, default=False
        ``run`` takes ``normals=None`` (none given) and estimates them itself, where it reads
        them; otherwise the front estimates every point's normals first.
    """

    name: str
    options: type[MethodOptions]
    run: Callable[..., Any]
    summary: str
    estimates_normals: bool = False


@dataclass(frozen=True)
class LazyRun:
    """A method's ``run``, imported from ``module`` when first called.

    A method package registers it, so that the registry and the options (the command line's
    flags) load without the method's numerical libraries: ``pointparts decompose`` reads its
    file, or refuses it, before scipy is imported.
    """

    module: str

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return importlib.import_module(self.module).run(*args, **kwargs)


def lazy_exports(package: str, sources: dict[str, str],
                 names: list[str]) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """A method package's module ``__getattr__`` and ``__dir__``: each public name is imported from
    its module (``sources``: name -> relative module) when first used, then kept."""

    def __getattr__(name: str) -> Any:
        if name not in sources:
            msg = f"module {package!r} has no attribute {name!r}"
            raise AttributeError(msg)
        value = getattr(importlib.import_module(sources[name], package), name)
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list[str]:
        return sorted({*vars(sys.modules[package]), *names})

    return __getattr__, __dir__


METHODS: dict[str, Method] = {}
"""Registered methods by name."""

NORMALS_POLICIES = ("auto", "use", "orient", "ignore")
"""What decompose() does with given normals (see its ``normals_policy``)."""


def register_method(method: Method) -> Method:
    """Add ``method`` to :data:`METHODS` (its options class must carry the same name)."""
    if method.options.method != method.name:
        msg = f"{method.options.__name__}.method is {method.options.method!r}, not {method.name!r}"
        raise ValueError(msg)
    METHODS[method.name] = method
    return method


def resolve_method(method: str | MethodOptions, *, name: str = "method") -> MethodOptions:
    """The options object for ``method``: a registered name (its defaults) or options itself."""
    if isinstance(method, MethodOptions):
        return method
    if isinstance(method, str) and method in METHODS:
        return METHODS[method].options()
    choices = ", ".join(repr(m) for m in sorted(METHODS))
    msg = f"{name} must be one of {choices} or an options object such as ConvexityOptions(), got {method!r}"
    raise InvalidInputError(msg)
