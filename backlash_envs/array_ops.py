"""Array namespaces, so that the physics is written once and runs on floats or on arrays.

Every physics function takes ``xp``: :data:`SCALAR` (Python floats, ``math``) for the single env,
where a NumPy call on a one-element array would cost more than the arithmetic itself, or
:mod:`numpy` for the batched env and the controllers. Both namespaces offer the same names.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

#: Float namespace with NumPy's names: ``exp, sin, cos, tanh, sqrt, abs, minimum, maximum, floor``.
SCALAR = SimpleNamespace(
    exp=math.exp,
    sin=math.sin,
    cos=math.cos,
    tanh=math.tanh,
    sqrt=math.sqrt,
    abs=abs,
    minimum=min,
    maximum=max,
    floor=math.floor,
)

#: Errors that float arithmetic raises where NumPy would return ``inf`` or ``nan``.
FLOAT_ERRORS = (OverflowError, ValueError, ZeroDivisionError)

__all__ = ["SCALAR", "FLOAT_ERRORS", "np"]
