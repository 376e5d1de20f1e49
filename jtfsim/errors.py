"""The package's one error type for bad input, its warning type, and the one-line form of a message."""

MESSAGE_LIMIT = 300  # characters of a one-line message; the rest is cut, marked with "..."


class JtfsimError(ValueError):
    """Bad input: a scenario, model or design request that cannot be honoured.

    The message names the field, the value found and the rule broken, on one line.
    """


class JtfsimWarning(UserWarning):
    """Something the user asked for that jtfsim did, but that they may not have meant."""


def one_line(text: object, limit: int = MESSAGE_LIMIT) -> str:
    """`text` on one printable line of at most `limit` characters (control characters escaped)."""
    text = str(text)
    cut = len(text) > 4 * limit
    text = text[: 4 * limit]  # a huge message (a value's repr) is cut before it is scanned
    # escape what a terminal or a log would break on: line breaks, NULs, lone surrogates
    text = " ".join(text.split()) if any(c in text for c in "\n\r\t\v\f") else text
    text = "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)
    text = text.encode("utf-8", "backslashreplace").decode("utf-8")
    return text[: limit - 3] + "..." if cut or len(text) > limit else text


def expect(value: object, types: type | tuple[type, ...], name: str, expected: str) -> None:
    """Refuse a value of the wrong type with a one-line JtfsimError: ``name: expected ..., found T``.

    A bool is not taken for a number (``True`` is an int to Python, not to a scenario).
    """
    types = types if isinstance(types, tuple) else (types,)
    if (isinstance(value, bool) and bool not in types) or not isinstance(value, types):
        raise JtfsimError(f"{name}: expected {expected}, found {type(value).__name__}")
