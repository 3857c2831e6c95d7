"""``ampc``'s network: what it reads (:func:`features`), the weights and their scaling (:class:`Network`) and the fit (:func:`fit`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

#: What the network reads: ``estimates`` (the default: the estimated output and input disturbance)
#: or ``observation`` (``v_prev`` instead, the observation alone; an ablation).
INPUTS = ("estimates", "observation")


#: What it gives: ``plan`` (the default: the planned output, through nmpc's inverse) or ``command``
#: (``v`` itself, as an agent on one observation gives it; an ablation).
OUTPUTS = ("plan", "command")


def features(obs: dict[str, Any], x: np.ndarray, u: np.ndarray, d: np.ndarray, n: int, inputs: str = "estimates") -> np.ndarray:
    """The network's inputs, ``(rows, F)``: the tracking errors ``x1 - y_r`` (and ``x2 - y_r'`` for
    ``n >= 2``), the states, the reference's derivatives, then the estimated output and the input
    disturbance (``inputs="estimates"``: ``F = 2 n + 5``) or the last command ``v_prev``
    (``"observation"``: ``F = 2 n + 4``).

    :param obs: the observation's entries by name (floats or arrays over the rows).
    :param x: the states, ``(n, rows)``.
    :param u: the estimated actuator output, ``(rows,)``.
    :param d: the input disturbance, ``(rows,)``.
    :param n: the plant's order.
    :param inputs: one of :data:`INPUTS`.
    """
    rows = x.shape[1]

    def entry(name: str) -> np.ndarray:
        return np.broadcast_to(np.asarray(obs[name], dtype=np.float64), (rows,))

    reference = [entry("yr")] + [entry(f"yr_d{k}") for k in range(1, n + 1)]
    v_prev = entry("v_prev") if inputs == "observation" else None
    return np.stack(feature_list(list(x), reference, u, d, v_prev, inputs), axis=1)


def feature_list(x: list[Any], reference: list[Any], u: Any, d: Any, v_prev: Any, inputs: str = "estimates") -> list[Any]:
    """The features in order, each a float or a row of floats (:func:`features` stacks them): the
    errors ``x_1 - y_r`` (and ``x_2 - y_r'`` from order 2), the states, the reference's derivatives,
    then ``u_hat, d`` or ``v_prev``.

    :param x: the states.
    :param reference: ``y_r, y_r', ..., y_r^(n)``.
    :param u: the estimated actuator output.
    :param d: the estimated input disturbance.
    :param v_prev: the last command (read with ``inputs="observation"``).
    :param inputs: one of :data:`INPUTS`.
    """
    errors = [x[0] - reference[0], x[1] - reference[1]] if len(x) >= 2 else [x[0] - reference[0]]
    tail = [u, d] if inputs == "estimates" else [v_prev]
    return [*errors, *x, *reference, *tail]


class Network:
    """A multilayer perceptron in NumPy, ``tanh`` between its layers: scaled inputs in, ``u_d - u_hat``
    (or ``v``, with ``output="command"``) out, rescaled.

    :param weights: per layer ``(inputs, outputs)``.
    :param biases: per layer ``(outputs,)``.
    :param mean: the features' mean.
    :param scale: the features' standard deviation.
    :param out_scale: the output's scale.
    :param inputs: what it reads (:data:`INPUTS`).
    :param output: what it gives (:data:`OUTPUTS`).
    :param dt: the control period it was trained at, s.
    """

    def __init__(
        self,
        weights: list[np.ndarray],
        biases: list[np.ndarray],
        mean: np.ndarray,
        scale: np.ndarray,
        out_scale: float,
        inputs: str = "estimates",
        output: str = "plan",
        dt: float = 0.01,
    ) -> None:
        self.weights = [np.asarray(w, dtype=np.float64) for w in weights]
        self.biases = [np.asarray(b, dtype=np.float64) for b in biases]
        self.mean, self.scale, self.out_scale = np.asarray(mean, dtype=np.float64), np.asarray(scale, dtype=np.float64), float(out_scale)
        self.inputs, self.output, self.dt = inputs, output, float(dt)
        # :meth:`one`'s buffers, made at its first call.
        self._first: np.ndarray = np.zeros(0)
        self._layers: list[tuple[np.ndarray, np.ndarray, np.ndarray, bool]] | None = None

    def __call__(self, inputs: np.ndarray) -> np.ndarray:
        """The outputs ``(rows,)`` of the features ``(rows, F)``."""
        h = (inputs - self.mean) / self.scale
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            h = h @ w + b
            if i < last:
                h = np.tanh(h)
        return h[:, 0] * self.out_scale

    def one(self, inputs: np.ndarray) -> float:
        """The output for one row of features ``(F,)``, as a float (:meth:`__call__` on a row), into
        buffers of its own: on one row, NumPy's allocations cost more than the arithmetic."""
        if self._layers is None:
            last = len(self.weights) - 1
            self._first = np.empty(self.mean.shape)
            self._layers = [(w, b, np.empty(w.shape[1]), i < last) for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True))]
        h = np.divide(np.subtract(inputs, self.mean, out=self._first), self.scale, out=self._first)
        for w, b, buffer, hidden in self._layers:
            h = np.add(np.dot(h, w, out=buffer), b, out=buffer)
            if hidden:
                np.tanh(h, out=h)
        return float(h[0]) * self.out_scale

    def save(self, path: Path) -> None:
        """Write the network to ``path`` (``.npz``)."""
        arrays: dict[str, Any] = {f"w{i}": w for i, w in enumerate(self.weights)} | {f"b{i}": b for i, b in enumerate(self.biases)}
        arrays |= {"inputs": np.array(self.inputs), "output": np.array(self.output), "dt": np.array(self.dt)}
        np.savez(path, mean=self.mean, scale=self.scale, out_scale=np.array(self.out_scale), **arrays)

    @classmethod
    def read(cls, path: Path) -> Network:
        """The network written to ``path`` by :meth:`save`."""
        with np.load(path) as data:
            layers = sum(1 for key in data.files if key.startswith("w"))
            return cls(
                [data[f"w{i}"] for i in range(layers)],
                [data[f"b{i}"] for i in range(layers)],
                data["mean"],
                data["scale"],
                float(data["out_scale"]),
                str(data["inputs"]),
                str(data["output"]),
                float(data["dt"]),
            )


def fit(data: np.ndarray, labels: np.ndarray, seed: int, hidden: tuple[int, ...], epochs: int, start: Network | None = None, **kinds: Any) -> Network:
    """A network fitted to ``labels`` by Adam on the mean squared error (torch, then NumPy weights).

    :param data: the features, ``(samples, F)``.
    :param labels: ``u_d - u_hat`` (or ``v``), ``(samples,)``.
    :param seed: torch's seed.
    :param hidden: the hidden layers' widths.
    :param epochs: passes over the data.
    :param start: the weights to start from (the last round's), or ``None``.
    :param kinds: :class:`Network`'s ``inputs``, ``output`` and ``dt``.
    """
    import torch

    from agents.common.agent_policy import one_torch_thread

    with one_torch_thread():
        return _fit(torch, data, labels, seed, hidden, epochs, start, kinds)


def _fit(
    torch: Any, inputs: np.ndarray, labels: np.ndarray, seed: int, hidden: tuple[int, ...], epochs: int, start: Network | None, kinds: dict[str, Any]
) -> Network:
    torch.manual_seed(seed)
    mean, scale = (start.mean, start.scale) if start is not None else (inputs.mean(axis=0), inputs.std(axis=0) + 1e-6)
    out_scale = start.out_scale if start is not None else float(labels.std() + 1e-9)
    sizes = [inputs.shape[1], *hidden, 1]
    layers: list[Any] = []
    for i in range(len(sizes) - 1):
        layers.append(torch.nn.Linear(sizes[i], sizes[i + 1], dtype=torch.float64))
        if i < len(sizes) - 2:
            layers.append(torch.nn.Tanh())
    model = torch.nn.Sequential(*layers)
    if start is not None:
        with torch.no_grad():
            for layer, w, b in zip(model[::2], start.weights, start.biases, strict=True):
                layer.weight.copy_(torch.as_tensor(w.T))
                layer.bias.copy_(torch.as_tensor(b))
    x = torch.as_tensor((inputs - mean) / scale, dtype=torch.float64)
    y = torch.as_tensor(labels / out_scale, dtype=torch.float64)
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-3)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimizer, T_max=epochs)
    batch = 2048
    generator = torch.Generator().manual_seed(seed)
    for _ in range(epochs):
        order = torch.randperm(len(x), generator=generator)
        for k in range(0, len(x), batch):
            index = order[k : k + batch]
            loss = torch.mean((model(x[index])[:, 0] - y[index]) ** 2)
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
        schedule.step()
    linear = list(model[::2])
    weights = [layer.weight.detach().numpy().T.copy() for layer in linear]
    return Network(weights, [layer.bias.detach().numpy().copy() for layer in linear], mean, scale, out_scale, **kinds)
