"""Frequencies of recorded motion: the matrix-pencil method.

A signal that is a sum of damped sinusoids sampled at a fixed interval,
``y_k = Σ_p c_p z_p^k`` with ``z_p = exp(s_p Δt)``, makes every Hankel
matrix of it have rank equal to the number of poles. The poles are the
eigenvalues of ``V₁⁺ V₂``, with V the dominant right singular vectors of
the Hankel matrix of all channels stacked and V₁, V₂ its rows without the
last and without the first (Hua & Sarkar 1990). For exact sums of
sinusoids the frequencies come out to rounding, whatever the record length
(a few periods suffice); a constant (static deflection) is a pole z = 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Pole:
    omega: float  # angular frequency [rad/s] (≥ 0)
    decay: float  # Re s [1/s]
    amplitude: float  # largest |c_p| over the channels (pairs: 2 |c|)


def poles(signals, dt: float, order: int | None = None, pencil: int | None = None,
          rank_tol: float = 1e-9) -> list[Pole]:
    """Poles of ``signals`` (channels × samples) with model ``order``
    (number of complex poles: 2 per sinusoid, 1 per constant; default: the
    numerical rank of the Hankel matrix, singular values above ``rank_tol``
    of the largest), sorted by frequency; conjugate pairs are returned once."""
    Y = np.atleast_2d(np.asarray(signals, dtype=float))
    nch, N = Y.shape
    Lp = pencil or min(N // 3, 200)
    H = np.vstack([np.lib.stride_tricks.sliding_window_view(y, Lp + 1) for y in Y])
    _, sv, Vh = np.linalg.svd(H, full_matrices=False)
    if order is None:
        order = int(np.count_nonzero(sv > rank_tol * sv[0]))
    if not order < Lp < N - order:
        raise ValueError(f"pencil {Lp} must lie between the order {order} and N − order ({N - order})")
    V = Vh[:order].T  # (Lp + 1, order)
    z = np.linalg.eigvals(np.linalg.pinv(V[:-1]) @ V[1:])
    s = np.log(z.astype(complex)) / dt
    # amplitudes: least squares on the Vandermonde matrix of z
    k = np.arange(N)
    Z = z[None, :] ** k[:, None]
    C = np.linalg.lstsq(Z, Y.T.astype(complex), rcond=None)[0]  # (order, nch)
    amp = np.abs(C).max(axis=1)
    out: list[Pole] = []
    used = np.zeros(len(z), dtype=bool)
    for i in np.argsort(np.abs(s.imag)):
        if used[i]:
            continue
        used[i] = True
        a = amp[i]
        if abs(s[i].imag) > 1e-9 / dt:  # pair it with its conjugate
            j = np.argmin(np.where(used, np.inf, np.abs(s - np.conj(s[i]))))
            if not used[j]:
                used[j] = True
                a = amp[i] + amp[j]
        out.append(Pole(float(abs(s[i].imag)), float(s[i].real), float(a)))
    return sorted(out, key=lambda p: p.omega)


def frequencies(signals, dt: float, count: int, order: int | None = None, *,
                min_amplitude: float = 1e-6) -> np.ndarray:
    """The ``count`` lowest oscillation frequencies [rad/s] whose amplitude
    exceeds ``min_amplitude`` × the largest amplitude of an oscillating pole."""
    ps = [p for p in poles(signals, dt, order) if p.omega > 0]
    if not ps:
        raise AssertionError("no oscillating pole")
    big = max(p.amplitude for p in ps)
    ws = [p.omega for p in ps if p.amplitude >= min_amplitude * big]
    if len(ws) < count:
        raise AssertionError(f"only {len(ws)} oscillating poles above the threshold: {ws}")
    return np.array(ws[:count])


def trapezoidal_period_error(omega: float, dt: float) -> float:
    """Relative frequency error of the trapezoidal rule (generalised-α with
    ρ∞ = 1 on a linear system): ω_h = (2/Δt) arctan(ω Δt / 2)."""
    return 1.0 - 2.0 / (dt * omega) * np.arctan(omega * dt / 2)
