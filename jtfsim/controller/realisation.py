"""Discrete state-space realisations of the controller's filters (numpy only).

`filter_realisation` is scipy.signal.tf2ss's controllable canonical form, element for
element; `shared_realisation` puts filters over one denominator on shared states (a 2-DOF
PID's reference path adds no state, so the loop's poles do not depend on the weights).
"""

from __future__ import annotations

import numpy as np

from jtfsim.controller.filters import DiscreteFilter


def filter_realisation(filt: DiscreteFilter):
    """Discrete (A, B, C, D) of a DiscreteFilter (controllable canonical form).

    The realisation of scipy.signal.tf2ss, element for element (num and den share a length
    and den[0] = 1), without importing scipy.signal.
    """
    if filt.order == 0:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[filt.num[0]]])
    num, den = np.asarray(filt.num, float), np.asarray(filt.den, float)
    n = filt.order
    a = np.vstack([-den[None, 1:], np.eye(n - 1, n)])
    c = (num[1:] - num[0] * den[1:])[None, :]
    return a, np.eye(n, 1), c, np.array([[num[0]]])


def shared_realisation(filters: list[DiscreteFilter]):
    """One (A, B, C, D) for filters with a common denominator, one input each (observer form).

    The states are shared, so A is the denominator's alone: whatever the numerators, the
    realisation has the same poles (a 2-DOF PID's reference path adds no state).
    """
    den = np.asarray(filters[0].den, float)
    if any(len(f.den) != len(den) or not np.allclose(f.den, den, rtol=1e-12, atol=0) for f in filters):
        raise ValueError("shared_realisation: the filters' denominators differ")
    n = den.size - 1
    nums = np.array([f.num for f in filters], float)  # den[0] == 1, same length (DiscreteFilter)
    d = nums[:, :1].T
    a = np.zeros((n, n))
    a[:, 0] = -den[1:]
    a[: n - 1, 1:] = np.eye(n - 1)
    b = (nums[:, 1:] - nums[:, :1] * den[1:]).T
    c = np.zeros((1, n))
    if n:
        c[0, 0] = 1.0
    return a, b, c, d
