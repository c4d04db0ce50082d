"""argparse ``type=`` parsers for numbers and vectors, with one-line messages.

Each raises ``argparse.ArgumentTypeError`` naming what was expected and what was given;
the CLI's parser turns that into one stderr line and exit code 2. Non-finite numbers (nan,
inf) are refused everywhere.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

__all__ = ["finite_float", "finite_numbers", "float_in", "int_at_least", "int_in",
           "nonnegative_float", "positive_float", "vector3"]

_COUNTS = {1: "one", 2: "two", 3: "three", 4: "four", 5: "five", 6: "six"}


def finite_float(text: str) -> float:
    """A finite number."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def positive_float(text: str) -> float:
    """A finite number > 0."""
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def nonnegative_float(text: str) -> float:
    """A finite number >= 0."""
    value = finite_float(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}")
    return value


def float_in(low: float, high: float, *, low_open: bool = False,
             high_open: bool = False) -> Callable[[str], float]:
    """A finite number in [low, high] (either end open on request)."""
    lo, hi = ("(" if low_open else "["), (")" if high_open else "]")

    def parse(text: str) -> float:
        value = finite_float(text)
        if (value < low or value > high or (low_open and value == low)
                or (high_open and value == high)):
            raise argparse.ArgumentTypeError(f"expected a number in {lo}{low:g}, {high:g}{hi}, "
                                             f"got {text!r}")
        return value

    parse.__name__ = f"number in {lo}{low:g}, {high:g}{hi}"
    return parse


def _integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None


def int_at_least(minimum: int) -> Callable[[str], int]:
    """An integer >= ``minimum``."""

    def parse(text: str) -> int:
        value = _integer(text)
        if value < minimum:
            raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {value}")
        return value

    parse.__name__ = f"integer >= {minimum}"
    return parse


def int_in(low: int, high: int) -> Callable[[str], int]:
    """An integer in [low, high]."""

    def parse(text: str) -> int:
        value = _integer(text)
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"expected an integer in [{low}, {high}], "
                                             f"got {value}")
        return value

    parse.__name__ = f"integer in [{low}, {high}]"
    return parse


def finite_numbers(names: str, noun: str = "numbers",
                   unit: str = "") -> Callable[[str], tuple[float, ...]]:
    """Comma-separated finite numbers, one per comma-separated name of ``names`` ("X,Y,Z");
    ``noun`` and ``unit`` say what they are in the messages ("altitudes", " [km]")."""
    count = len(names.split(","))

    def parse(text: str) -> tuple[float, ...]:
        try:
            values = tuple(float(p) for p in text.split(","))
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {names} {noun}{unit}, got {text!r}") \
                from None
        if len(values) != count or not all(math.isfinite(v) for v in values):
            raise argparse.ArgumentTypeError(f"expected {_COUNTS.get(count, count)} finite "
                                             f"{noun} {names}{unit}, got {text!r}")
        return values

    parse.__name__ = f"{names} {noun}"
    return parse


#: Three finite numbers X,Y,Z (a leading minus is fine: ``--axis -1,0,0``).
vector3 = finite_numbers("X,Y,Z")
