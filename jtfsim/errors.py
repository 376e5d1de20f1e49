"""The package's one error type for bad input."""


class JtfsimError(ValueError):
    """Bad input: a scenario, model or design request that cannot be honoured.

    The message names the field, the value found and the rule broken, on one line.
    """
