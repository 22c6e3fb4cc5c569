"""Euler–Bernoulli beam references of the stiffening tests (Hermite
elements, independent of ffr-reduce and ffr-sim).

* ``Beam`` — a uniform beam of ``elements`` cubic Hermite elements, DOFs
  (w, w') per node, consistent mass, and the geometric stiffness
  ``∫ N(x) H_a' H_b' dx`` of an axial force N(x) (4-point Gauss per
  element: exact for N of degree ≤ 2).
* ``rotating_frequencies`` — ω / sqrt(EI/(ρAL⁴)) of a cantilever
  rotating about an axis through its root (hub radius 0), nondimensional
  speed Ω̄: flapwise (out of the plane of rotation)
  ``K + Ω̄² K_G(N̂)``, chordwise (in the plane) ``K + Ω̄² (K_G(N̂) − M)``,
  N̂(x) = (1 − x²)/2 the centrifugal tension of unit Ω̄ (L = EI = ρA = 1).
* ``pinned_frequencies`` — the pinned–pinned beam under an axial force P.
* ``spin_up`` — the in-plane deflection of a cantilever on a hub that is
  spun up, in the rotating frame (Kane, Ryan & Banerjee 1987):
  ``ρA (v̈ + Ω̇ x − Ω² v) + EI v'''' − (N v')' = 0``, N = ρAΩ²(L² − x²)/2,
  the term in N dropped without stiffening; projected on the lowest
  non-rotating modes and integrated with scipy's DOP853 to 1e-10.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla
from scipy.integrate import solve_ivp

_GX, _GW = np.polynomial.legendre.leggauss(4)


def _hermite(s: float, l: float):
    """Cubic Hermite shape functions and x-derivatives on [0, l], s ∈ [0, 1]."""
    H = np.array([1 - 3 * s**2 + 2 * s**3, l * (s - 2 * s**2 + s**3), 3 * s**2 - 2 * s**3, l * (-s**2 + s**3)])
    dH = np.array([-6 * s + 6 * s**2, l * (1 - 4 * s + 3 * s**2), 6 * s - 6 * s**2, l * (-2 * s + 3 * s**2)]) / l
    d2H = np.array([-6 + 12 * s, l * (-4 + 6 * s), 6 - 12 * s, l * (-2 + 6 * s)]) / l**2
    return H, dH, d2H


class Beam:
    """Uniform Hermite beam on [0, L]; matrices over all 2(ne + 1) DOFs."""

    def __init__(self, L: float = 1.0, EI: float = 1.0, rhoA: float = 1.0, elements: int = 40):
        self.L, self.EI, self.rhoA, self.ne = L, EI, rhoA, elements
        n = 2 * (elements + 1)
        self.K = np.zeros((n, n))
        self.M = np.zeros((n, n))
        l = L / elements
        for e in range(elements):
            d = slice(2 * e, 2 * e + 4)
            for g, w in zip(_GX, _GW):
                s = 0.5 * (g + 1)
                H, _, d2H = _hermite(s, l)
                self.K[d, d] += 0.5 * l * w * EI * np.outer(d2H, d2H)
                self.M[d, d] += 0.5 * l * w * rhoA * np.outer(H, H)

    def geometric(self, N) -> np.ndarray:
        """∫ N(x) H_a' H_b' dx for a function N(x)."""
        n = self.K.shape[0]
        G = np.zeros((n, n))
        l = self.L / self.ne
        for e in range(self.ne):
            d = slice(2 * e, 2 * e + 4)
            for g, w in zip(_GX, _GW):
                s = 0.5 * (g + 1)
                _, dH, _ = _hermite(s, l)
                G[d, d] += 0.5 * l * w * N(l * (e + s)) * np.outer(dH, dH)
        return G

    def load(self, q) -> np.ndarray:
        """Consistent nodal load of a distributed load q(x)."""
        f = np.zeros(self.K.shape[0])
        l = self.L / self.ne
        for e in range(self.ne):
            for g, w in zip(_GX, _GW):
                s = 0.5 * (g + 1)
                H, _, _ = _hermite(s, l)
                f[2 * e:2 * e + 4] += 0.5 * l * w * q(l * (e + s)) * H
        return f

    def clamped(self) -> np.ndarray:
        """Free DOFs of the cantilever (w = w' = 0 at x = 0)."""
        return np.arange(2, self.K.shape[0])

    def pinned(self) -> np.ndarray:
        """Free DOFs of the pinned–pinned beam (w = 0 at both ends)."""
        n = self.K.shape[0]
        return np.array([i for i in range(n) if i not in (0, n - 2)])


def _eig(K, M, dofs):
    lam = sla.eigh(K[np.ix_(dofs, dofs)], M[np.ix_(dofs, dofs)], eigvals_only=True)
    return np.sqrt(np.clip(lam, 0.0, None)) * np.sign(lam)


def rotating_frequencies(omega_bar: float, direction: str, modes: int = 2, elements: int = 60) -> np.ndarray:
    """ω̄ = ω / sqrt(EI/(ρAL⁴)) of the rotating cantilever (hub radius 0);
    ``direction`` "flap" or "chord" (module documentation)."""
    b = Beam(elements=elements)
    Kt = b.K + omega_bar**2 * b.geometric(lambda x: 0.5 * (1 - x * x))
    if direction == "chord":
        Kt = Kt - omega_bar**2 * b.M
    elif direction != "flap":
        raise ValueError(direction)
    return _eig(Kt, b.M, b.clamped())[:modes]


def pinned_frequencies(P: float, L: float, EI: float, rhoA: float, modes: int = 2,
                       elements: int = 60) -> np.ndarray:
    """ω [rad/s] of the pinned–pinned beam under the axial force P (tension > 0)."""
    b = Beam(L, EI, rhoA, elements)
    return _eig(b.K + b.geometric(lambda x: P), b.M, b.pinned())[:modes]


def spin_up_omega(t, omega_s: float, T: float):
    """Ω(t) = (Ω_s/T)(t − (T/2π) sin(2πt/T)) for t < T, then Ω_s, and Ω̇."""
    t = np.asarray(t, dtype=float)
    w = np.where(t < T, omega_s / T * (t - T / (2 * math.pi) * np.sin(2 * math.pi * t / T)), omega_s)
    dw = np.where(t < T, omega_s / T * (1 - np.cos(2 * math.pi * t / T)), 0.0)
    return w, dw


def spin_up_angle(t, omega_s: float, T: float):
    """θ(t) = ∫ Ω: (Ω_s/T)(t²/2 + (T/2π)² (cos(2πt/T) − 1)) for t < T,
    then Ω_s (t − T/2)."""
    t = np.asarray(t, dtype=float)
    a = T / (2 * math.pi)
    return np.where(t < T, omega_s / T * (0.5 * t * t + a * a * (np.cos(t / a) - 1)), omega_s * (t - T / 2))


def spin_up(times, *, L, EI, rhoA, omega_s, T, stiffening: bool, modes: int = 4,
            elements: int = 40) -> np.ndarray:
    """In-plane tip deflection v(L, t) [m] at ``times`` (module documentation)."""
    b = Beam(L, EI, rhoA, elements)
    d = b.clamped()
    lam, V = sla.eigh(b.K[np.ix_(d, d)], b.M[np.ix_(d, d)])
    V = V[:, :modes]  # mass-normalised
    k = V.T @ b.K[np.ix_(d, d)] @ V
    g = V.T @ b.geometric(lambda x: 0.5 * rhoA * (L * L - x * x))[np.ix_(d, d)] @ V if stiffening else 0 * k
    f = V.T @ b.load(lambda x: rhoA * x)[d]
    tip = V[-2]  # w at x = L

    def rhs(t, y):
        q, dq = y[:modes], y[modes:]
        w, dw = spin_up_omega(t, omega_s, T)
        return np.concatenate([dq, -(k + w * w * (g - np.eye(modes))) @ q - dw * f])

    sol = solve_ivp(rhs, (0.0, float(times[-1])), np.zeros(2 * modes), method="DOP853",
                    t_eval=times, rtol=1e-10, atol=1e-13)
    if not sol.success:
        raise RuntimeError(sol.message)
    return tip @ sol.y[:modes]
