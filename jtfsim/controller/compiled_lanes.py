"""`VectorController.update` compiled with numba (optional): one call a tick instead of some thirty numpy calls.

The kernel runs each lane through the vector controller's own operations, in the same order
and on the same float64 values (numba fuses no multiply-add without fastmath), so every lane's
command, integral, filter state and limit flag are the numpy path's bit for bit
(tests/test_compiled_lanes.py). Used only when numba imports (``pip install -e ".[fast]"``);
``JTFSIM_PYTHON_LAWS=1`` forces the numpy path. Compiled on first use, cached on disk by numba.
"""

from __future__ import annotations

import functools
import os

_ENV = "JTFSIM_PYTHON_LAWS"


def kernel():
    """The compiled update, or None (numba absent, or the numpy path forced)."""
    if os.environ.get(_ENV, "") not in ("", "0"):
        return None
    return _compiled()


@functools.cache
def _compiled():
    try:
        from numba import njit
    except ImportError:
        return None

    @njit(nogil=True, cache=True)
    def update(reference, theta, tau_s, gains, sos_of, sections, state, integral, derivative, last_error, last_v, fresh, at_limit, u):
        # gains[:, c]: kp, p weight, d weight, half ki dt, a, g, Q gain, limit, -limit (VectorController's)
        for i in range(u.shape[0]):
            r, th = reference[i], theta[i]
            error = r - th
            v = gains[i, 2] * r - th
            if fresh[i]:  # no derivative kick on the first sample
                last_v[i], last_error[i], fresh[i] = v, error, False
            d = gains[i, 4] * derivative[i] + gains[i, 5] * (v - last_v[i])
            derivative[i] = d
            last_v[i] = v
            step = gains[i, 3] * (error + last_error[i])
            last_error[i] = error
            out = gains[i, 0] * (gains[i, 1] * r - th) + integral[i] + step + d
            q = tau_s[i] * gains[i, 6]
            lane = sos_of[i]
            if lane >= 0:
                for s in range(sections.shape[0]):
                    y = sections[s, 0, lane] * q + state[s, 0, lane]
                    state[s, 0, lane] = sections[s, 1, lane] * q - sections[s, 3, lane] * y + state[s, 1, lane]
                    state[s, 1, lane] = sections[s, 2, lane] * q - sections[s, 4, lane] * y
                    q = y
            out += q
            limit, negative = gains[i, 7], gains[i, 8]
            at_limit[i] = out >= limit or out <= negative
            high, low = out > limit, out < negative
            # clamping anti-windup: hold the integrator while saturated and the error pushes further
            if not ((high and not step < 0) or (low and not step > 0)):
                integral[i] = integral[i] + step
            u[i] = limit if high else (negative if low else out)

    return update
