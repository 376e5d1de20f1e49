"""One mathtext cache for every figure of a process.

matplotlib caches parsed mathtext per parser, and each renderer (each `savefig`) makes a new
parser, so a label such as ``$\\theta_r$`` is parsed again for every figure: in a `reproduce`
run that parsing was most of the time spent saving figures. The parse depends only on the
output type and the arguments, not on the parser instance, so one cache per output type gives
the same pixels (tests/test_figures.py compares the bytes) at a third less CPU per run.
"""

from __future__ import annotations

import functools

from matplotlib import mathtext

_CACHE_SIZE = 4096


def share_parse_cache() -> bool:
    """Route every parser's cached parse through one cache per output type (idempotent).

    False, and nothing changed, where this matplotlib's parser does not have the shape assumed.
    """
    parser = mathtext.MathTextParser
    cached = getattr(parser, "_parse_cached", None)
    if getattr(cached, "_jtfsim_shared", False):
        return True
    parse = getattr(cached, "__wrapped__", None)
    if parse is None or not hasattr(parser("agg"), "_output_type"):
        return False
    first_of_kind: dict[str, mathtext.MathTextParser] = {}

    @functools.lru_cache(maxsize=_CACHE_SIZE)
    def parse_once(kind, *args):
        return parse(first_of_kind[kind], *args)

    def shared(self, *args):
        kind = self._output_type
        first_of_kind.setdefault(kind, self)
        return parse_once(kind, *args)

    shared._jtfsim_shared = True
    shared.original = cached
    shared.cache_info = parse_once.cache_info
    parser._parse_cached = shared
    return True
