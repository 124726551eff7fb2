"""Full ellipsoid (3-D) and ellipse (2-D) fit for the magnetometer (beyond the device).

docs/device.md 4.4 names the 3-axis ellipsoid fit as the exact but costly form of the
soft-iron correction; the device uses the per-axis method (1.19)..(1.22) instead.
This module runs on the host: it fits a centre ``c`` (hard iron) and a symmetric
positive-definite soft-iron matrix ``W`` such that ``|W (m - c)| = radius`` on the
data; the device applies the result with ``mag_calibrate_matrix_apply``
(``models/calibration.py``), so the module adds no blocks of its own.

Method (linear least squares on the general quadric):

1. centre and scale the points (mean, RMS distance) so the fit is well conditioned
   and the origin lies inside the ellipsoid;
2. solve ``u^T A u + 2 g^T u = 1`` for the symmetric ``A`` and ``g`` with
   :func:`numpy.linalg.lstsq` (``k (k + 3) / 2`` unknowns: 9 in 3-D, 5 in 2-D);
3. centre ``u_c = -A^-1 g``; then ``(u - u_c)^T A (u - u_c) = 1 + u_c^T A u_c``;
   the quadric is an ellipsoid when ``A / (1 + u_c^T A u_c)`` is positive definite;
4. ``W`` is the symmetric square root of that matrix (eigen-decomposition), brought
   back to the original units and scaled to the requested radius.

The cheap methods are its special case: for an axis-aligned ellipsoid with semi-axes
``r_i`` the fitted ``W`` is diagonal, ``diag(avg / r_i)`` with ``avg = mean(r_i)``
when normalised to the mean semi-axis (the default): exactly the scales of (1.21);
and ``c`` is the (1.11) offset ``(max + min) / 2``.

Degenerate data raise :class:`ModelError` naming the problem: too few points, points
in a plane (or on a line, in 2-D), points that do not determine a unique quadric,
or a fitted quadric that is not an ellipsoid. Planar data are **not** silently fitted
in 2-D: a turn about z alone says nothing about the z axis, so the caller must choose
:func:`fit_ellipse` on x, y explicitly.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from .blocks import Block, ModelError
from .calibration import MatrixCalibration, as_samples
from .design import Design

FloatArray = npt.NDArray[np.float64]
Normalise = Literal["semi_axes", "data"]

#: smallest ratio of the thinnest to the widest principal RMS extent of the data
#: accepted as "not in a plane" (a flat turn with 1 % noise has about 0.01)
PLANAR_TOL = 0.02
#: smallest relative singular value of the quadric design matrix (unique solution)
RANK_TOL = 1e-9


@dataclass(frozen=True, eq=False)
class EllipsoidFit:
    """A fitted ellipsoid (k = 3) or ellipse (k = 2).

    Attributes:
        centre: (k,) centre c, the hard-iron offset [counts].
        matrix: (k, k) symmetric positive-definite soft-iron matrix W [1].
        radius: ``|W (m - c)|`` on the fitted surface [counts].
        semi_axes: (k,) semi-axes of the fitted surface, ascending [counts].
        axes: (k, k) unit directions of the semi-axes, as columns.
        rms_residual: RMS of ``|W (m - c)| - radius`` over the data [counts].
    """

    centre: FloatArray
    matrix: FloatArray
    radius: float
    semi_axes: FloatArray
    axes: FloatArray
    rms_residual: float

    @property
    def calibration(self) -> MatrixCalibration:
        """The fit as ``W (m - c)``, with the parameters of ``mag_calibrate_matrix_apply``."""
        return MatrixCalibration(centre=self.centre.copy(), matrix=self.matrix.copy())

    def apply(self, samples: npt.ArrayLike) -> FloatArray:
        """``W (m - c)`` for every row of ``(N, k)`` samples."""
        return self.calibration.apply(samples)


def _quadric_columns(u: FloatArray) -> FloatArray:
    """Design matrix of ``u^T A u + 2 g^T u``: squares, 2 u_i u_j (i < j), 2 u_i."""
    k = u.shape[1]
    cols = [u[:, i] ** 2 for i in range(k)]
    cols += [2.0 * u[:, i] * u[:, j] for i in range(k) for j in range(i + 1, k)]
    cols += [2.0 * u[:, i] for i in range(k)]
    return np.column_stack(cols)


def _unpack(v: FloatArray, k: int) -> tuple[FloatArray, FloatArray]:
    a = np.diag(v[:k])
    n = k
    for i in range(k):
        for j in range(i + 1, k):
            a[i, j] = a[j, i] = v[n]
            n += 1
    return a, v[n:n + k]


def _fit(
    points: npt.ArrayLike,
    k: int,
    where: str,
    field_strength: float | None,
    normalise: Normalise,
    planar_tol: float,
) -> EllipsoidFit:
    shape = "ellipsoid" if k == 3 else "ellipse"
    n_unknown = k * (k + 3) // 2
    m = np.asarray(points, dtype=float)
    if m.ndim == 2 and m.shape[1] == k and m.shape[0] < n_unknown:
        raise ModelError(
            f"{where}: too few points: {m.shape[0]} (an {shape} fit needs at least {n_unknown})"
        )
    m = as_samples(m, k, where, min_rows=n_unknown)
    if normalise not in ("semi_axes", "data"):
        raise ModelError(f"{where}: normalise = {normalise!r}: expected 'semi_axes' or 'data'")
    if field_strength is not None and not field_strength > 0.0:
        raise ModelError(f"{where}: field_strength = {field_strength!r}: expected a number > 0")

    mean = m.mean(axis=0)
    d = m - mean
    s = float(np.sqrt(np.mean(np.sum(d * d, axis=1))))
    if s == 0.0:
        raise ModelError(f"{where}: all points are the same: no {shape} to fit")
    u = d / s

    spread = np.linalg.svd(u, compute_uv=False)
    thickness = float(spread[-1] / spread[0])
    if thickness < planar_tol:
        if k == 3:
            raise ModelError(
                f"{where}: points lie in a plane (thickness ratio {thickness:.2g} < "
                f"{planar_tol:g}): a turn about one axis does not determine an ellipsoid; "
                "turn about more axes, or fit x, y with fit_ellipse"
            )
        raise ModelError(
            f"{where}: points lie on a line (thickness ratio {thickness:.2g} < "
            f"{planar_tol:g}): no ellipse to fit"
        )

    design = _quadric_columns(u)
    sv = np.linalg.svd(design, compute_uv=False)
    if sv[-1] < RANK_TOL * sv[0]:
        raise ModelError(
            f"{where}: the points do not determine a unique quadric (rank-deficient fit, "
            f"singular value ratio {sv[-1] / sv[0]:.2g}): sample more orientations"
        )
    v, *_ = np.linalg.lstsq(design, np.ones(m.shape[0]), rcond=None)
    a, g = _unpack(v, k)
    try:
        uc = -np.linalg.solve(a, g)
    except np.linalg.LinAlgError as exc:
        raise ModelError(f"{where}: the fitted quadric has no centre: not an {shape}") from exc
    a_unit = a / (1.0 + float(uc @ a @ uc))
    lam, vec = np.linalg.eigh(a_unit)
    if not np.all(lam > 0.0):
        raise ModelError(
            f"{where}: the fitted quadric is not an {shape} (eigenvalues "
            f"{np.array2string(lam, precision=3)}): the data are not on an {shape}"
        )

    centre = mean + s * uc
    semi = s / np.sqrt(lam)  # ascending lam -> descending semi-axes
    w_unit = (vec * (np.sqrt(lam) / s)) @ vec.T  # |w_unit (m - c)| = 1 on the surface
    w_unit = 0.5 * (w_unit + w_unit.T)
    if field_strength is not None:
        radius = float(field_strength)
    elif normalise == "semi_axes":
        radius = float(semi.mean())
    else:
        radius = float(np.mean(np.linalg.norm((m - centre) @ w_unit.T, axis=1)))
    w = radius * w_unit
    norms = np.linalg.norm((m - centre) @ w.T, axis=1)
    order = np.argsort(semi)
    return EllipsoidFit(
        centre=centre,
        matrix=w,
        radius=radius,
        semi_axes=semi[order],
        axes=vec[:, order],
        rms_residual=float(np.sqrt(np.mean((norms - radius) ** 2))),
    )


def fit_ellipsoid(
    points: npt.ArrayLike,
    field_strength: float | None = None,
    normalise: Normalise = "semi_axes",
    planar_tol: float = PLANAR_TOL,
) -> EllipsoidFit:
    """Fit an ellipsoid to ``(N, 3)`` magnetometer samples (N >= 9).

    Args:
        points: samples over many orientations [counts or any unit].
        field_strength: radius of the calibrated sphere; ``None`` to take it from
            the data (``normalise``).
        normalise: ``"semi_axes"``: radius = mean semi-axis of the fit (the ``avg`` of
            (1.20), so axis-aligned data reproduce (1.21)); ``"data"``: radius = mean
            ``|W_1 (m - c)|`` over the points, ``W_1`` the unit-radius matrix.
        planar_tol: data thinner than this (smallest / largest principal extent)
            count as planar and raise.
    """
    return _fit(points, 3, "fit_ellipsoid", field_strength, normalise, planar_tol)


def fit_ellipse(
    points: npt.ArrayLike,
    field_strength: float | None = None,
    normalise: Normalise = "semi_axes",
    planar_tol: float = PLANAR_TOL,
) -> EllipsoidFit:
    """Fit an ellipse to ``(N, 2)`` samples of x, y (N >= 5): the exact 2-D soft iron.

    Same arguments as :func:`fit_ellipsoid`; collinear data raise. It is the
    least-squares form of the rotation method (1.13)..(1.18), which uses only the
    farthest and the nearest point.
    """
    return _fit(points, 2, "fit_ellipse", field_strength, normalise, planar_tol)


def blocks(design: Design) -> list[Block]:
    """No blocks: the fit runs on the host, ``mag_calibrate_matrix_apply`` applies it."""
    del design
    return []
