"""The command line's argument types: each turns one option's text into a value or says in one line why not."""

from __future__ import annotations

import argparse
import math


def path(text: str) -> str:
    """A path given on the command line: not empty (an empty one would mean the working directory)."""
    if not text:
        raise argparse.ArgumentTypeError("an empty path")
    return text


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None


def count(text: str) -> int:
    """A whole number, also written as 1e4."""
    value = _number(text)
    if not math.isfinite(value) or value != int(value):
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}")
    return int(value)


MAX_ROBUSTNESS_SETS = 1000  # a few hours of 2-core work at most


def sets(text: str) -> int:
    """How many parameter sets a robustness study draws: a whole number from 1 to MAX_ROBUSTNESS_SETS."""
    value = count(text)
    if not 1 <= value <= MAX_ROBUSTNESS_SETS:
        raise argparse.ArgumentTypeError(f"{value} parameter sets: give 1 to {MAX_ROBUSTNESS_SETS}")
    return value


def scheduler(text: str) -> str:
    """A scheduler address: not empty (an empty one would silently mean the batch engine)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty address: give tcp://HOST:PORT or local")
    return text


def finite(text: str) -> float:
    """A finite number."""
    value = _number(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return value


def positive(text: str) -> float:
    """A finite number above zero."""
    value = finite(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"not a positive number: {text!r}")
    return value


def _column_roles(text: str) -> dict[str, str]:
    """NAME -> COLUMN of a ``NAME=COLUMN,...`` text (items without '=' are left to the log reader)."""
    pairs = (item.partition("=") for item in text.split(","))
    return {name.strip(): column.strip() for name, sep, column in pairs if sep}


class MergedColumns(argparse.Action):
    """--columns given more than once: the mappings merged into one ``NAME=COLUMN,...`` text, since
    keeping only the last would drop the first silently; a NAME given two different columns is refused."""

    def __call__(self, parser, namespace, values, option_string=None):
        earlier = getattr(namespace, self.dest, None)
        if earlier:
            known = _column_roles(earlier)
            for name, column in _column_roles(values).items():
                if known.get(name, column) != column:
                    parser.error(
                        f"--columns: {name} is given twice ({name}={known[name]} and {name}={column}); "
                        "give each name one column"
                    )
            # a name given again with the same column is said once (the log reader refuses repeats)
            new = [item for item in values.split(",") if item.partition("=")[0].strip() not in known]
            values = ",".join([earlier, *new])
        setattr(namespace, self.dest, values)
