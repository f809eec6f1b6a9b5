"""Small feed-forward networks (tanh hidden layers, linear output) on flat parameter vectors.

Parameter layout: for each layer l = 1..L, the weight matrix W_l of shape (n_l, n_{l-1}) in
row-major order, then its bias b_l (n_l,). ``sizes = (n_in, h_1, ..., h_k, n_out)``.

The Jacobian of the outputs with respect to the parameters is analytic (back-propagation of
each output separately, e.g. Hagan & Menhaj, "Training feedforward networks with the Marquardt
algorithm", IEEE Trans. Neural Networks 5(6), 1994, eqs. 12-17): what Levenberg-Marquardt needs.
Training uses the numpy functions (batched matrix products); inference benchmarks use the numba
kernels, which loop over samples the way an on-board implementation would.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


def n_params(sizes: tuple[int, ...] | list[int]) -> int:
    """Number of weights and biases of a network with layer sizes ``sizes``."""
    return int(sum(sizes[i + 1] * (sizes[i] + 1) for i in range(len(sizes) - 1)))


def init_params(sizes: tuple[int, ...] | list[int], rng: np.random.Generator) -> np.ndarray:
    """Glorot-uniform weights, zero biases (Glorot & Bengio 2010), as one flat vector."""
    out = []
    for i in range(len(sizes) - 1):
        fan_in, fan_out = sizes[i], sizes[i + 1]
        lim = math.sqrt(6.0 / (fan_in + fan_out))
        out.append(rng.uniform(-lim, lim, size=fan_out * fan_in))
        out.append(np.zeros(fan_out))
    return np.concatenate(out)


def unpack(
    params: np.ndarray, sizes: tuple[int, ...] | list[int]
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Views (W_l, b_l) into the flat vector."""
    layers = []
    k = 0
    for i in range(len(sizes) - 1):
        n_in, n_out = sizes[i], sizes[i + 1]
        w = params[k : k + n_in * n_out].reshape(n_out, n_in)
        k += n_in * n_out
        b = params[k : k + n_out]
        k += n_out
        layers.append((w, b))
    return layers


def forward(params: np.ndarray, sizes: tuple[int, ...] | list[int], x: np.ndarray) -> np.ndarray:
    """Network outputs for inputs ``x`` (N, n_in) -> (N, n_out)."""
    layers = unpack(params, sizes)
    a = x
    for w, b in layers[:-1]:
        a = np.tanh(a @ w.T + b)
    w, b = layers[-1]
    return a @ w.T + b


def forward_jacobian(
    params: np.ndarray, sizes: tuple[int, ...] | list[int], x: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Outputs (N, n_out) and their Jacobian w.r.t. the parameters (N, n_out, n_params).

    Back-propagation per output (Hagan & Menhaj 1994): with a_l = tanh(z_l), the sensitivity of
    output k to z_l is D_l = (D_{l+1} W_{l+1}) * (1 - a_l^2), and d y_k / d W_l[j, i] =
    D_l[k, j] a_{l-1}[i], d y_k / d b_l[j] = D_l[k, j].
    """
    layers = unpack(params, sizes)
    n = x.shape[0]
    acts = [x]
    a = x
    for w, b in layers[:-1]:
        a = np.tanh(a @ w.T + b)
        acts.append(a)
    w_out, b_out = layers[-1]
    y = a @ w_out.T + b_out
    n_out = sizes[-1]
    jac = np.zeros((n, n_out, n_params(sizes)))
    offs = []
    k = 0
    for i in range(len(sizes) - 1):
        offs.append(k)
        k += sizes[i + 1] * (sizes[i] + 1)
    # Output layer: y_k depends only on row k of W_out and b_out[k].
    h = sizes[-2]
    o = offs[-1]
    for kk in range(n_out):
        jac[:, kk, o + kk * h : o + (kk + 1) * h] = acts[-1]
        jac[:, kk, o + n_out * h + kk] = 1.0
    # Hidden layers, from the last backwards: D has shape (N, n_out, n_l).
    d = w_out[None, :, :] * (1.0 - acts[-1] ** 2)[:, None, :]
    for li in range(len(layers) - 2, -1, -1):
        n_l, n_prev = sizes[li + 1], sizes[li]
        o = offs[li]
        jac[:, :, o : o + n_l * n_prev] = (d[:, :, :, None] * acts[li][:, None, None, :]).reshape(
            n, n_out, n_l * n_prev
        )
        jac[:, :, o + n_l * n_prev : o + n_l * n_prev + n_l] = d
        if li > 0:
            w_l = layers[li][0]
            d = (d @ w_l) * (1.0 - acts[li] ** 2)[:, None, :]
    return y, jac


def flops_per_sample(sizes: tuple[int, ...] | list[int]) -> tuple[int, int]:
    """(multiply-adds counted as 2 flops, tanh evaluations) for one forward pass."""
    fl = sum(2 * sizes[i] * sizes[i + 1] + sizes[i + 1] for i in range(len(sizes) - 1))
    return int(fl), int(sum(sizes[1:-1]))


@njit(cache=True, fastmath=True)
def forward_into(params: np.ndarray, sizes: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """Numba forward pass for one sample: ``x`` (n_in,) -> ``out`` (n_out,); sizes as int64 array.

    Written as plain loops over a small scratch buffer, the way an on-board implementation would
    evaluate it (no allocation beyond two scratch vectors of the widest layer).
    """
    width = 0
    for i in range(sizes.shape[0]):
        width = max(width, sizes[i])
    a = np.empty(width)
    z = np.empty(width)
    for i in range(sizes[0]):
        a[i] = x[i]
    k = 0
    n_layers = sizes.shape[0] - 1
    for li in range(n_layers):
        n_in = sizes[li]
        n_out = sizes[li + 1]
        for j in range(n_out):
            s = params[k + n_in * n_out + j]
            row = k + j * n_in
            for i in range(n_in):
                s += params[row + i] * a[i]
            z[j] = s
        k += n_in * n_out + n_out
        if li < n_layers - 1:
            for j in range(n_out):
                a[j] = math.tanh(z[j])
        else:
            for j in range(n_out):
                out[j] = z[j]


@njit(cache=True, fastmath=True)
def forward_batch(params: np.ndarray, sizes: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Numba forward pass over rows of ``x`` (N, n_in) -> (N, n_out), one sample at a time."""
    n = x.shape[0]
    out = np.empty((n, sizes[sizes.shape[0] - 1]))
    for r in range(n):
        forward_into(params, sizes, x[r], out[r])
    return out
