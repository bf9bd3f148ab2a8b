"""One root error class for cocarry; subclasses carry the data that explains them."""

from __future__ import annotations

from collections.abc import Iterable


class CocarryError(Exception):
    """Root of every error raised on purpose by cocarry."""


class FileKeyError(CocarryError, ValueError):
    """A data file (a scenario, a robot description...) that cannot be loaded, by key.

    Attributes:
        source: The file (or shipped name) being loaded.
        key: Dotted path of the offending key (``"human.path[1].speed_mps"``).
        problem: What is wrong.
        valid: What would have been accepted (keys, names or a description).
    """

    def __init__(self, source: str, key: str, problem: str, valid: Iterable[str] = ()) -> None:
        self.source = source
        self.key = key
        self.problem = problem
        self.valid = tuple(valid)
        shown = f"; valid: {', '.join(self.valid)}" if self.valid else ""
        super().__init__(f"{source}: {key or '<top level>'}: {problem}{shown}")


class UnknownNameError(CocarryError, KeyError):
    """A name (robot, frame, object, scenario, option...) that does not exist.

    Attributes:
        kind: What was looked up, e.g. ``"robot"`` or ``"frame"``.
        name: The name that was asked for.
        valid: Every name that would have been accepted.
    """

    def __init__(self, kind: str, name: object, valid: Iterable[str], where: str = "") -> None:
        self.kind = kind
        self.name = name
        self.valid = sorted(valid)
        self.where = where
        location = f" in {where}" if where else ""
        shown = ", ".join(self.valid)
        super().__init__(f"unknown {kind} {name!r}{location}; valid {kind}s: {shown}")

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


class InvalidValueError(CocarryError, ValueError):
    """A parameter whose value is out of its valid domain.

    Attributes:
        name: The parameter's name.
        value: The bad value.
        expected: A human-readable statement of what is valid.
    """

    def __init__(self, name: str, value: object, expected: str) -> None:
        self.name = name
        self.value = value
        self.expected = expected
        super().__init__(f"invalid {name} = {value!r}: expected {expected}")


def require_positive(name: str, value: float) -> float:
    """Return ``value`` if it is a finite number > 0, else raise :class:`InvalidValueError`."""
    if not (isinstance(value, int | float) and value > 0 and value < float("inf")):
        raise InvalidValueError(name, value, "a finite number > 0")
    return float(value)


def require_choice(kind: str, name: str, valid: Iterable[str], where: str = "") -> str:
    """Return ``name`` if it is one of ``valid``, else raise :class:`UnknownNameError`."""
    valid = list(valid)
    if name not in valid:
        raise UnknownNameError(kind, name, valid, where)
    return name


def reraise_interrupt(exc: BaseException) -> None:
    """Raise the ``KeyboardInterrupt`` or ``SystemExit`` that ``exc`` carries, if any.

    A signal that arrives inside a compiled call (numba, a C solver) can come out as a
    ``SystemError`` or another ``Exception`` whose cause or context is the
    ``KeyboardInterrupt``. Every catch-all of the control loop calls this first, so that
    an interrupt is never counted as a controller failure and answered by a fallback.
    """
    seen: set[int] = set()
    current: BaseException | None = exc
    while current is not None and id(current) not in seen:
        if isinstance(current, KeyboardInterrupt | SystemExit):
            raise current
        seen.add(id(current))
        current = current.__cause__ or current.__context__
