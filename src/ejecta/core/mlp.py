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

from ejecta.core.lambert import terminal_speeds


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


@njit(cache=True, fastmath=True, inline="always")
def _tanh(x: float) -> float:
    """tanh via one exp: 1 - 2 / (exp(2x) + 1); absolute error ~1e-16, 2-3x cheaper than libm's
    tanh in a scalar loop (the network's cost is mostly its activations)."""
    if x > 20.0:
        return 1.0
    if x < -20.0:
        return -1.0
    return 1.0 - 2.0 / (math.exp(2.0 * x) + 1.0)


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
    _forward_scratch(params, 0, sizes, 0, sizes.shape[0] - 1, a, z, out, 0)


@njit(cache=True, fastmath=True)
def forward_batch(params: np.ndarray, sizes: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Numba forward pass over rows of ``x`` (N, n_in) -> (N, n_out), one sample at a time."""
    n = x.shape[0]
    out = np.empty((n, sizes[sizes.shape[0] - 1]))
    for r in range(n):
        forward_into(params, sizes, x[r], out[r])
    return out


@njit(cache=True, fastmath=True)
def _forward_scratch(
    params: np.ndarray,
    p0: int,
    sizes: np.ndarray,
    s0: int,
    n_layers: int,
    a: np.ndarray,
    z: np.ndarray,
    out: np.ndarray,
    o0: int,
) -> None:
    """One network (parameters from ``params[p0:]``, sizes ``sizes[s0:s0+n_layers+1]``) on the
    input already in ``a``; writes its outputs to ``out[o0:]``. ``a`` and ``z`` are scratch."""
    k = p0
    for li in range(n_layers):
        n_in = sizes[s0 + li]
        n_out = sizes[s0 + li + 1]
        for j in range(n_out):
            s = params[k + n_in * n_out + j]
            row = k + j * n_in
            for i in range(n_in):
                s += params[row + i] * a[i]
            z[j] = s
        k += n_in * n_out + n_out
        if li < n_layers - 1:
            for j in range(n_out):
                a[j] = _tanh(z[j])
        else:
            for j in range(n_out):
                out[o0 + j] = z[j]


@njit(cache=True, fastmath=True)
def forward_multi_batch(
    params: np.ndarray, sizes: np.ndarray, n_layers: np.ndarray, x: np.ndarray
) -> np.ndarray:
    """Several networks on the same inputs, sample by sample, no allocation per sample.

    ``params``: all networks' parameters concatenated; ``sizes``: their size tuples concatenated;
    ``n_layers[m]``: layer count of network m. Outputs are concatenated in network order.
    """
    n = x.shape[0]
    n_nets = n_layers.shape[0]
    width = 0
    n_out_tot = 0
    s0 = 0
    for m in range(n_nets):
        for i in range(n_layers[m] + 1):
            width = max(width, sizes[s0 + i])
        n_out_tot += sizes[s0 + n_layers[m]]
        s0 += n_layers[m] + 1
    a = np.empty(width)
    z = np.empty(width)
    out = np.empty((n, n_out_tot))
    for r in range(n):
        p0 = 0
        s0 = 0
        o0 = 0
        for m in range(n_nets):
            for i in range(sizes[s0]):
                a[i] = x[r, i]
            _forward_scratch(params, p0, sizes, s0, n_layers[m], a, z, out[r], o0)
            for li in range(n_layers[m]):
                p0 += sizes[s0 + li + 1] * (sizes[s0 + li] + 1)
            o0 += sizes[s0 + n_layers[m]]
            s0 += n_layers[m] + 1
    return out


@njit(cache=True, fastmath=True)
def izzo_surrogate_batch(
    mu: float,
    r1: np.ndarray,
    r2: np.ndarray,
    tof: np.ndarray,
    params: np.ndarray,
    sizes: np.ndarray,
    scal: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The ``izzo`` surrogate end to end, per sample: geometry, one network for log(1 + x),
    Izzo's closed-form reconstruction of v1, v2 (Izzo 2015, Algorithm 1 lines 21-25).

    ``scal = (x_center[0], x_center[1], x_scale[0], x_scale[1], y_mean, y_std)``. This is the
    on-board form of :class:`ejecta.guidance.features.IzzoFeatures` + the network, for timing
    against the exact solver; r_min is not computed here.
    """
    n = r1.shape[0]
    v1 = np.empty((n, 3))
    v2 = np.empty((n, 3))
    width = 0
    for i in range(sizes.shape[0]):
        width = max(width, sizes[i])
    a = np.empty(width)
    z = np.empty(width)
    o = np.empty(1)
    nl = sizes.shape[0] - 1
    for k in range(n):
        x1, y1, z1 = r1[k, 0], r1[k, 1], r1[k, 2]
        x2, y2, z2 = r2[k, 0], r2[k, 1], r2[k, 2]
        r1n = math.sqrt(x1 * x1 + y1 * y1 + z1 * z1)
        r2n = math.sqrt(x2 * x2 + y2 * y2 + z2 * z2)
        c = math.sqrt((x2 - x1) ** 2 + (y2 - y1) ** 2 + (z2 - z1) ** 2)
        s = 0.5 * (r1n + r2n + c)
        a1x, a1y, a1z = x1 / r1n, y1 / r1n, z1 / r1n
        a2x, a2y, a2z = x2 / r2n, y2 / r2n, z2 / r2n
        hx = a1y * a2z - a1z * a2y
        hy = a1z * a2x - a1x * a2z
        hz = a1x * a2y - a1y * a2x
        hn = math.sqrt(hx * hx + hy * hy + hz * hz)
        hx /= hn
        hy /= hn
        hz /= hn
        lam2 = max(0.0, 1.0 - c / s)
        lam = math.sqrt(lam2)
        sg = 1.0
        if hz < 0.0:
            lam = -lam
            sg = -1.0
        t = math.sqrt(2.0 * mu / (s * s * s)) * tof[k]
        a[0] = (lam - scal[0]) / scal[2]
        a[1] = (math.log(t) - scal[1]) / scal[3]
        _forward_scratch(params, 0, sizes, 0, nl, a, z, o, 0)
        x = math.expm1(scal[4] + scal[5] * o[0])
        vr1, vr2, vt1, vt2 = terminal_speeds(mu, s, c, r1n, r2n, lam, lam2, x)
        vt1 *= sg
        vt2 *= sg
        v1[k, 0] = vr1 * a1x + vt1 * (hy * a1z - hz * a1y)
        v1[k, 1] = vr1 * a1y + vt1 * (hz * a1x - hx * a1z)
        v1[k, 2] = vr1 * a1z + vt1 * (hx * a1y - hy * a1x)
        v2[k, 0] = vr2 * a2x + vt2 * (hy * a2z - hz * a2y)
        v2[k, 1] = vr2 * a2y + vt2 * (hz * a2x - hx * a2z)
        v2[k, 2] = vr2 * a2z + vt2 * (hx * a2y - hy * a2x)
    return v1, v2
