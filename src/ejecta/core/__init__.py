"""Numba kernels on plain float64 arrays: no classes, no units, no I/O.

Gravity kernels share one calling convention so that jitted integrators can take any of them::

    accel_into(r, data, out) -> None    # r, out: float64[3] body-fixed [m], [m/s^2]
    potential_at(r, data) -> float      # U with a = grad U (U = mu/r for a point mass)

``data`` is a tuple of arrays/floats owned by the model object (``GravityModel.kernel_data``).
"""
