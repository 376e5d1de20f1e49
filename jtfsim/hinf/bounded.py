"""Run a computation in a child process under a time bound: SLICOT cannot be interrupted from Python.

SLICOT routines (tf-to-ss conversion, norms, Riccati solvers) can loop without end on some
inputs and ignore SIGINT; only a separate process can be stopped. `run_bounded` forks a
child, waits at most `timeout_s` for its answer and kills it otherwise. Inside a child,
nested calls run inline: the outer bound already applies to them.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable
from typing import Any

from jtfsim.errors import JtfsimError, one_line

_inside_child = False  # True in a process run_bounded started


def _child(conn, fn, args) -> None:
    global _inside_child
    _inside_child = True
    try:
        conn.send(_outcome(fn, args))
    finally:
        conn.close()


def _outcome(fn, args) -> tuple[str, Any]:
    """("ok", result), ("bad input", message) for a JtfsimError, ("numerical", "Type: message") for
    an arithmetic or value error (what numerical libraries raise on badly scaled data), ("failed", ...)
    for anything else."""
    try:
        return "ok", fn(*args)
    except JtfsimError as err:
        return "bad input", str(err)
    except (ArithmeticError, ValueError) as err:
        return "numerical", one_line(f"{type(err).__name__}: {err}", 200)
    except Exception as err:  # noqa: BLE001 - reported to the parent as text
        return "failed", one_line(f"{type(err).__name__}: {err}", 200)


def _answer(outcome: tuple[str, Any], failed: Callable[[str], BaseException], numerical) -> Any:
    status, payload = outcome
    if status == "ok":
        return payload
    if status == "bad input":
        raise JtfsimError(payload)
    raise (numerical or failed)(payload) if status == "numerical" else failed(payload)


def run_bounded(
    fn: Callable[..., Any],
    args: tuple,
    timeout_s: float,
    *,
    timed_out: str,
    failed: Callable[[str], BaseException],
    numerical: Callable[[str], BaseException] | None = None,
) -> Any:
    """fn(*args) in a child process; JtfsimError(`timed_out`) if it takes longer than `timeout_s`.

    A JtfsimError in the child is raised here with its message; an arithmetic or value error
    becomes `numerical("Type: message")` (default `failed`), any other exception
    `failed("Type: message")`; a child that dies without answering is a JtfsimError. fn, args
    and the result must be picklable when the platform cannot fork.
    """
    if _inside_child:
        return _answer(_outcome(fn, args), failed, numerical)
    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    ctx = multiprocessing.get_context(method)
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(child, fn, args), daemon=True)
    proc.start()
    child.close()
    try:
        if not parent.poll(timeout_s):
            raise JtfsimError(timed_out)
        try:
            outcome = parent.recv()
        except EOFError:
            raise JtfsimError(
                "the H-infinity design crashed (its child process exited without a result); check the weights w1/w2"
            ) from None
    finally:
        if proc.is_alive():
            proc.kill()
        proc.join(1.0)
        parent.close()
    return _answer(outcome, failed, numerical)
