"""The float namespace's transcendental functions: NumPy's bits, Python floats and ``math``'s float errors."""

import math
import warnings

import numpy as np
import pytest

from backlash_envs import array_ops

CHOICES = {
    "as-imported": lambda name: getattr(array_ops.SCALAR, name),
    "chosen-again": array_ops._same_bits,
    "numpy-bits": array_ops._numpy_bits,
}


@pytest.mark.parametrize("choice", list(CHOICES))
def test_the_float_namespaces_transcendentals_give_numpys_bits_floats_and_maths_errors(choice):
    rng = np.random.default_rng(7)  # arguments the import's probe never saw
    arguments = np.concatenate([rng.uniform(-30.0, 30.0, 20_000), rng.normal(0.0, 1e-3, 2_000), 10.0 ** rng.uniform(-12, 2.8, 2_000)])
    functions = {name: CHOICES[choice](name) for name in array_ops.TRANSCENDENTALS}
    for name, function in functions.items():
        x = np.abs(arguments) if name == "log1p" else arguments
        got, want = [function(value) for value in x.tolist()], getattr(np, name)(x).tolist()
        assert all(type(value) is float for value in got), name
        assert got == want, (name, sum(a != b for a, b in zip(got, want, strict=True)))
        assert function.__name__ == name
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(OverflowError):
            functions["exp"](1000.0)
        with pytest.raises(ValueError):
            functions["log1p"](-1.0)
        with pytest.raises(ValueError):
            functions["sin"](math.inf)
        assert functions["exp"](-1000.0) == 0.0 and math.isnan(functions["exp"](math.nan)) and functions["exp"](math.inf) == math.inf
        # About each edge of math's errors (exp's overflow, log1p's -1), and past the wrapper's own
        # cheaper test of the safe range: math's error where it raises, NumPy's bits where it does not.
        overflow = 709.782712893384  # the largest float whose exp is finite
        edges = {
            "exp": [708.9, 709.0, 709.5, overflow, math.nextafter(overflow, math.inf), 709.79, 1e308],
            "log1p": [-0.49, -0.5, -0.75, math.nextafter(-1.0, 0.0), -1.0, -1.5, -math.inf],
        }
        for name, values in edges.items():
            for value in values:
                try:
                    getattr(math, name)(value)
                except (OverflowError, ValueError) as error:
                    with pytest.raises(type(error)):
                        functions[name](value)
                else:
                    assert functions[name](value) == float(getattr(np, name)(value)), (name, value)


@pytest.mark.parametrize(
    ("name", "safe", "near"),
    [
        ("exp", [-700.0, 0.5, 708.9], [709.0, 709.5, math.nan]),
        ("log1p", [-0.49, 0.0, 1e300], [-0.5, -0.9, math.nan]),
        ("sin", [-1e300, 0.5, 1e300], [math.inf, -math.inf, math.nan]),
        ("tanh", [-1e300, 0.5, 1e300], [math.inf, -math.inf, math.nan]),
    ],
)
def test_numpys_bits_call_maths_function_only_near_its_errors(monkeypatch, name, safe, near):
    # Inside the range where math's cannot raise, one comparison stands for its call (the cost the
    # single env's step saves); near an error, and on NaN, math's call decides.
    calls = []
    exact = getattr(math, name)
    monkeypatch.setattr(math, name, lambda x: calls.append(x) or exact(x))
    assert set(array_ops._SAFE) == set(array_ops.TRANSCENDENTALS)  # each has its range
    function = array_ops._numpy_bits(name)
    for value in safe:
        assert function(value) == float(getattr(np, name)(value))
    assert calls == []
    for value in near:
        try:
            function(value)
        except ValueError:  # sin's at +-inf, as math's
            pass
    assert len(calls) == len(near)


def one_ulp_off(exact, where):
    return lambda x: math.nextafter(exact(x), math.inf) if where(x) else exact(x)


@pytest.mark.parametrize("name", ["exp", "log1p", "tanh"])
def test_the_import_keeps_maths_function_where_it_agrees_and_takes_numpys_where_one_probed_argument_differs(monkeypatch, name):
    def exact(x):
        return float(getattr(np, name)(x))  # NumPy's bits on every CPU

    monkeypatch.setattr(math, name, exact)
    assert array_ops._same_bits(name) is exact
    monkeypatch.setattr(math, name, one_ulp_off(exact, lambda x: x == 0.5))
    assert array_ops._same_bits(name) is math.__dict__[name]  # 0.5 is not probed: no difference seen
    monkeypatch.setattr(math, name, one_ulp_off(exact, lambda x: x == 0.0))
    chosen = array_ops._same_bits(name)  # 0 is probed
    assert chosen.__wrapped__ is math.__dict__[name] and chosen(0.0) == exact(0.0)


@pytest.mark.parametrize("at", [-700.0, -3.0, -1e-8, 1e-8, 2e-5, 0.37, 9.0, 700.0])
def test_a_last_bit_difference_on_any_stretch_of_the_probes_range_is_seen(monkeypatch, at):
    # Off by one ulp from NumPy on |x| within 1.3 % below |at| (the probe's ratio is 1.0126), and at the ends.
    def exact(x):
        return float(np.exp(x))

    monkeypatch.setattr(math, "exp", exact)
    assert array_ops._same_bits("exp") is exact
    monkeypatch.setattr(math, "exp", one_ulp_off(exact, lambda x: 0.0 <= (at - x) / at <= 0.013))
    assert array_ops._same_bits("exp") is not math.exp
    if abs(at) in (1e-8, 700.0):  # the ends themselves are probed
        monkeypatch.setattr(math, "exp", one_ulp_off(exact, lambda x: x == at))
        assert array_ops._same_bits("exp") is not math.exp


def test_loop_runs_while_any_row_holds_and_not_once_when_none_does():
    # The rows of a batch run until the last one is done (the body must hold the finished ones);
    # one row of floats is its own any.
    def body(carry):
        values, steps = carry
        going = values < 3.0
        return np.where(going, values + 1.0, values), steps + 1

    values, steps = array_ops.NUMPY.loop(lambda carry: carry[0] < 3.0, body, (np.array([0.0, 2.5, 5.0]), 0))
    np.testing.assert_array_equal(values, [3.0, 3.5, 5.0])
    assert steps == 3
    assert array_ops.NUMPY.loop(lambda carry: carry[0] < 3.0, body, (np.array([4.0, 5.0]), 0))[1] == 0
    assert array_ops.SCALAR.loop(lambda x: x < 3.0, lambda x: x + 1.0, 0.5) == 3.5
    assert array_ops.SCALAR.loop(lambda x: x < 3.0, lambda x: x + 1.0, 7.0) == 7.0
    with pytest.raises(ValueError, match="ambiguous"):  # the float namespace's any is bool: one row only
        array_ops.SCALAR.loop(lambda x: x < 3.0, lambda x: x + 1.0, np.array([0.0, 1.0]))
