"""The float namespace's transcendental functions: NumPy's bits, Python floats and ``math``'s float errors."""

import math
import warnings

import numpy as np
import pytest

from backlash_envs import array_ops


@pytest.mark.parametrize("forced", [False, True], ids=["as-imported", "numpy-bits"])
def test_the_float_namespaces_transcendentals_give_numpys_bits_floats_and_maths_errors(forced):
    rng = np.random.default_rng(7)  # arguments the import's probe never saw
    arguments = np.concatenate([rng.uniform(-30.0, 30.0, 20_000), rng.normal(0.0, 1e-3, 2_000), 10.0 ** rng.uniform(-12, 2.8, 2_000)])
    for name in array_ops.TRANSCENDENTALS:
        function = array_ops._numpy_bits(name) if forced else getattr(array_ops.SCALAR, name)
        x = np.abs(arguments) if name == "log1p" else arguments
        got, want = [function(value) for value in x.tolist()], getattr(np, name)(x).tolist()
        assert all(type(value) is float for value in got), name
        assert got == want, (name, sum(a != b for a, b in zip(got, want, strict=True)))
    exp, log1p = (array_ops._numpy_bits(n) for n in ("exp", "log1p")) if forced else (array_ops.SCALAR.exp, array_ops.SCALAR.log1p)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(OverflowError):
            exp(1000.0)
        with pytest.raises(ValueError):
            log1p(-1.0)
        assert exp(-1000.0) == 0.0 and math.isnan(exp(math.nan)) and exp(math.inf) == math.inf


def test_the_import_keeps_maths_function_where_it_agrees_and_takes_numpys_where_one_probed_argument_differs(monkeypatch):
    def exact(x):
        return float(np.exp(x))  # NumPy's bits on every CPU

    monkeypatch.setattr(math, "exp", exact)
    assert array_ops._same_bits("exp") is exact
    monkeypatch.setattr(math, "exp", lambda x: math.nextafter(exact(x), math.inf) if x == 0.5 else exact(x))
    assert array_ops._same_bits("exp") is math.exp  # 0.5 is not probed: no difference seen
    monkeypatch.setattr(math, "exp", lambda x: math.nextafter(exact(x), math.inf) if x == 0.0 else exact(x))
    chosen = array_ops._same_bits("exp")  # 0 is probed
    assert chosen is not math.exp and chosen.__name__ == "exp" and chosen(0.0) == 1.0
