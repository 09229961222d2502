r"""Weighted least-squares fits of the paper's three quadratic equation-of-state forms.

Each form is :math:`z = c_0 + c_1 x + c_2 y + c_3 x^2 + c_4 x y` (section 6 of
Hoover & Hoover) with :math:`\delta\rho = \rho - 1`, :math:`\delta e = E/N - 1.443`,
:math:`\delta\tau = kT - 1`:

============  ========================  ===============  =====================
form          z                         (x, y)           noise
============  ========================  ===============  =====================
``PV/N``      :math:`P/\rho`            (dr, de)         in z and in de, correlated
``kT``        :math:`kT`                (dr, de)         in de only (kT is set exactly)
``e``         :math:`E/N`               (dr, dtau)       in z only
============  ========================  ===============  =====================

The paper prints the energy form in :math:`(\delta\rho, \delta e)`, which
cannot be meant (``e`` as a function of itself); it is the expansion in
:math:`(\delta\rho, \delta\tau)` (see :mod:`sph.eos`), and that is what we fit.

The isokinetic runs fix :math:`\rho` and :math:`kT` exactly and measure
:math:`P` and :math:`E`, so two forms have a noisy regressor :math:`\delta e`.
We use the effective-variance method [1]_: to first order the residual
:math:`r = z - f(x, y_{obs})` has variance

.. math::
    s^2 = \sigma_z^2 + b^2 \sigma_y^2 - 2 b\, \varrho\, \sigma_z \sigma_y,
    \qquad b = \partial f/\partial y = c_2 + c_4 x,

where :math:`\varrho` is the correlation of the noise in z and y.  For ``kT``
:math:`\sigma_z = 0`, so :math:`s = |b|\,\sigma_E`; for ``PV/N`` the
correlation matters: the block means of P and E from one run are correlated
(:math:`\varrho \approx 0.95` for the Posch fluid at unit density), and
ignoring it would overstate :math:`s` by a factor of about 1.5.  Because
:math:`b` depends on the coefficients, the weighted fit is iterated to a fixed
point (a few iterations; :math:`\delta e` spans about 0.3 while
:math:`\sigma_E \approx 10^{-3}`, so the first-order treatment is accurate).

The parameter covariance is :math:`(A^T S^{-2} A)^{-1}` from the final
weights, *not* rescaled by :math:`\chi^2/\mathrm{dof}`: the uncertainties are
those implied by the standard errors, and :math:`\chi^2/\mathrm{dof}` is
reported beside them so a misfit (a quadratic that cannot describe the data
within its error bars) is visible instead of being absorbed into wider bars.

References
----------
.. [1] J. Orear, "Least squares when both variables have uncertainties",
   Am. J. Phys. 50, 912 (1982), doi:10.1119/1.12972
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sph.eos import E0, KT0, PAPER, RHO0, QuadraticEOS

N_COEF = 5

#: Form name -> (storage key, formula).
FORMS = {
    "PV/N": ("PV_N", "PV/N = p0 + p1 dr + p2 de + p3 dr^2 + p4 dr de"),
    "kT": ("kT", "kT = t0 + t1 dr + t2 de + t3 dr^2 + t4 dr de"),
    "e": ("e", "e = e0 + e1 dr + e2 dtau + e3 dr^2 + e4 dr dtau"),
}

#: The coefficients as printed in section 6 (their last digit sets the paper's precision).
PAPER_PRINTED = {
    "PV/N": ("5", "8", "2.5", "9", "2"),
    "kT": ("1", "-1", "0.7", "-0.8", "-0.5"),
    "e": ("1.443", "1.5", "1.5", "2.4", "1.2"),
}


def paper_coefficients(form: str) -> np.ndarray:
    """The paper's coefficients of ``form`` (from :data:`sph.eos.PAPER`)."""
    return {"PV/N": PAPER.p, "kT": PAPER.t, "e": PAPER.e}[form]


def paper_precision(form: str) -> np.ndarray:
    """Half a unit of the last printed digit of each of the paper's coefficients."""
    out = []
    for s in PAPER_PRINTED[form]:
        decimals = len(s.split(".")[1]) if "." in s else 0
        out.append(0.5 * 10.0 ** -decimals)
    return np.array(out)


def design(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Design matrix ``(n, 5)`` with columns 1, x, y, x^2, x y."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    return np.column_stack([np.ones_like(x), x, y, x * x, x * y])


@dataclass(frozen=True)
class QuadraticFit:
    """Result of one weighted fit.

    ``residuals`` are :math:`(z - f)/s` per point (standard errors), ``sigma``
    the effective standard deviations :math:`s` used as weights.
    """

    form: str
    coef: np.ndarray
    cov: np.ndarray
    residuals: np.ndarray
    sigma: np.ndarray
    chi2: float
    dof: int
    iterations: int

    @property
    def err(self) -> np.ndarray:
        return np.sqrt(np.diag(self.cov))

    @property
    def formula(self) -> str:
        return FORMS[self.form][1]

    def __call__(self, x, y):
        """Evaluate the fitted form."""
        return design(np.atleast_1d(x), np.atleast_1d(y)) @ self.coef

    def todict(self) -> dict:
        return {"form": self.form, "coef": self.coef.tolist(), "err": self.err.tolist(),
                "chi2": self.chi2, "dof": self.dof}


def fit_quadratic(form: str, x, y, z, z_err, y_err=0.0, corr=0.0, max_iter: int = 100,
                  tol: float = 1e-10) -> QuadraticFit:
    """Fit :math:`z = c_0 + c_1 x + c_2 y + c_3 x^2 + c_4 x y` by effective-variance least squares.

    Parameters
    ----------
    form : str
        Name of the form (a key of :data:`FORMS`), used in messages.
    x, y, z : array (n,)
        Regressors and response.
    z_err, y_err : float or array (n,)
        Standard errors of z and y (0 where exact).
    corr : float or array (n,)
        Correlation of the errors of z and y at each point.

    Raises
    ------
    ValueError
        With fewer than 5 points, points that do not determine the 5
        coefficients, or effective variances that are not positive.
    """
    x, y, z = (np.asarray(a, dtype=np.float64).ravel() for a in (x, y, z))
    n = z.size
    z_err, y_err, corr = (np.broadcast_to(np.asarray(a, dtype=np.float64), (n,)) for a in (z_err, y_err, corr))
    if n < N_COEF:
        raise ValueError(f"{form}: {n} state points cannot fit {N_COEF} coefficients; need at least {N_COEF}")
    a = design(x, y)
    norms = np.linalg.norm(a, axis=0)
    if np.linalg.matrix_rank(a / np.where(norms > 0, norms, 1.0), tol=1e-8) < N_COEF:
        raise ValueError(f"{form}: the {n} state points do not determine its {N_COEF} coefficients "
                         "(need at least 3 densities and 2 temperatures)")
    coef = np.linalg.lstsq(a, z, rcond=None)[0]
    for it in range(1, max_iter + 1):
        b = coef[2] + coef[4] * x
        s2 = z_err**2 + (b * y_err) ** 2 - 2.0 * corr * b * z_err * y_err
        if np.any(~(s2 > 0)):
            k = int(np.argmax(~(s2 > 0)))
            raise ValueError(f"{form}: effective variance at point {k} must be > 0, got {s2[k]:.3g} "
                             "(zero error bars or a correlation of +-1)")
        s = np.sqrt(s2)
        aw = a / s[:, None]
        new = np.linalg.lstsq(aw, z / s, rcond=None)[0]
        cov = np.linalg.inv(aw.T @ aw)
        done = np.all(np.abs(new - coef) <= tol * (np.sqrt(np.diag(cov)) + np.abs(new)))
        coef = new
        if done:
            break
    resid = (z - a @ coef) / s
    return QuadraticFit(form, coef, cov, resid, s, float(resid @ resid), n - N_COEF, it)


def fit_eos(rho, kT, P, P_err, E, E_err, PE_corr=0.0) -> dict[str, QuadraticFit]:
    """Fit the three forms to state points (arrays of equal length).

    ``PE_corr`` is the correlation of the errors of the means of P and E from
    the same run (0 when unknown).  The points are taken in one canonical order
    (by rho, kT, P, E), so the fit does not depend on the order in which a
    process pool or a dask cluster happened to finish them: floating-point sums
    in another order differ in the last bits, and the iteration then stops elsewhere.
    """
    rho, kT, P, P_err, E, E_err, PE_corr = (np.broadcast_to(np.asarray(a, dtype=np.float64), np.shape(rho))
                                           for a in (rho, kT, P, P_err, E, E_err, PE_corr))
    order = np.lexsort((E, P, kT, rho))
    rho, kT, P, P_err, E, E_err, PE_corr = (a[order] for a in (rho, kT, P, P_err, E, E_err, PE_corr))
    dr, de, dtau = rho - RHO0, E - E0, kT - KT0
    return {
        "PV/N": fit_quadratic("PV/N", dr, de, P / rho, P_err / rho, E_err, PE_corr),
        "kT": fit_quadratic("kT", dr, de, kT, 0.0, E_err),
        "e": fit_quadratic("e", dr, dtau, E, E_err),
    }


def eos_from_fits(fits: dict[str, QuadraticFit], rho_range, e_range, name: str = "table") -> QuadraticEOS:
    """The :class:`sph.eos.QuadraticEOS` of fitted coefficients, valid in the given ranges."""
    return QuadraticEOS(p=fits["PV/N"].coef, t=fits["kT"].coef, e=fits["e"].coef,
                        rho_range=tuple(rho_range), e_range=tuple(e_range), name=name)
