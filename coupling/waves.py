r"""Wave transmission through the solid handshake: reflected, transmitted and absorbed energy.

A packet of plane waves at normal incidence, longitudinal (displacement along y) or transverse
(along x), meets the top coupling zone of a :class:`coupling.solid_band.SolidBand` at kT = 0:

* **MD -> SPH**: launched in the pure MD as a packet of the crystal's own lattice modes moving up,
  :math:`u_j = A\cos(q_0(y_j - y_c))\,e^{-(y_j - y_c)^2/2w^2}` on atom row ``j``, with the velocity
  that makes every Fourier component travel up, :math:`\hat v(q) = -i\,\omega(q)\,\hat u(q)`
  (:math:`\omega` odd in q) and :math:`\omega(q)` the rows' dispersion (:func:`row_dispersion`),
  so no part of it moves down;
* **SPH -> MD**: launched in the free SPH above as a packet of the SPH solid's own modes moving
  down (:func:`sph_packet`, dispersion :func:`sph_dispersion`) at the crystal's frequency
  :math:`\omega_0 = \omega(q_0)`.  (A packet driven by the boundary rows would carry, besides, the
  SPH's short-wave branch of the same frequency, which no crystal wave matches.)

The wavelength :math:`\lambda = 2\pi/q_0` is the crystal's at the packet's frequency (frequency is
what both sides share; the SPH's own wavelength differs by its dispersion), the envelope ``w``
is :math:`\lambda` (16% spectral width).  Energies are summed by region of the particles'
reference heights: *above* the top atom edge (the SPH zone), *below* the coupling zone (pure
MD and everything under it) and the *band* (the coupling zone), each with weighted kinetic and
potential/internal energy above the rest state, and :math:`A` the energy the fine-scale damping
took.  Measured once the packet has left the band (its energy below ``band_tol`` of the incident
one, after the packet's peak there): R (source side), T (far side), A and the band's remainder B;
energy conservation makes R + T + A + B = 1 to the integrators' error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .solid_band import BandParams, NativeAtoms, SolidBand

POLARIZATIONS = ("longitudinal", "transverse")
DIRECTIONS = ("md_to_sph", "sph_to_md")


def row_dispersion(potential, a: float, polarization: str):
    r"""Angular frequency :math:`\omega(q)` of the crystal's rows moving rigidly (wave vector along y).

    Harmonic lattice sums over the potential's bonds :math:`\mathbf b` from one atom (m = 1):
    :math:`\omega^2 = \sum_{\mathbf b} D_{\alpha\alpha}(\mathbf b)\,(1 - \cos q b_y)`, with the bond's
    force-constant tensor :math:`D = \phi''\hat b\hat b + (\phi'/b)(I - \hat b\hat b)` and
    :math:`\alpha` = y (longitudinal) or x (transverse), for the triangular crystal of lattice
    constant ``a`` with close-packed rows along x.  Returns a vectorised function of q.
    """
    pot = potential
    n = int(math.ceil(pot.r_cut / a)) + 1
    i, j = np.meshgrid(np.arange(-n, n + 1), np.arange(-n, n + 1), indexing="xy")
    bx = (a * (i + 0.5 * (j % 2))).ravel()
    by = (a * math.sqrt(3.0) / 2.0 * j).ravel()
    r = np.hypot(bx, by)
    use = (r > 0) & (r < pot.r_cut)
    bx, by, r = bx[use], by[use], r[use]
    h = 1e-5 * a
    phi1 = -pot(r)[1]  # phi'
    phi2 = -(pot(r + h)[1] - pot(r - h)[1]) / (2 * h)
    e = (by if polarization == "longitudinal" else bx) / r
    D = phi2 * e * e + phi1 / r * (1.0 - e * e)

    def omega(q):
        q = np.asarray(q, dtype=np.float64)
        w2 = np.sum(D * (1.0 - np.cos(np.multiply.outer(q, by))), axis=-1)
        return np.sqrt(np.maximum(w2, 0.0))

    return omega


def sph_dispersion(kernel, spacing: float, c: float):
    r"""Angular frequency of the SPH solid's plane waves along y on its square lattice, :math:`\omega(k) = c\,T(k)/T'(0)`.

    The SPH velocity gradient and the stress divergence of a mode :math:`e^{iky}` are both
    :math:`\propto T(k) = \sum_J w'(r_J)\,(\Delta y_J/r_J)\sin(k\Delta y_J)` (lattice sum over the
    neighbours :math:`J`, :mod:`sph.equations`), so :math:`\omega^2 \propto T^2`; ``c`` is the
    long-wave speed (the SPH moduli are calibrated to the crystal's, :class:`SolidBand`).  The
    branch rises to a largest frequency near :math:`\lambda = 4s` and falls to 0 at :math:`2s`.
    Returns ``(omega, k_max)``: the function and the wavenumber of the largest frequency.
    """
    n = int(math.ceil(kernel.dr / spacing))
    g = np.arange(-n, n + 1) * spacing
    X, Y = np.meshgrid(g, g, indexing="xy")
    r = np.hypot(X, Y).ravel()
    dy = Y.ravel()
    ok = (r > 0) & (r < kernel.dr)
    wy = kernel.derivative(r[ok]) * dy[ok] / r[ok]
    dy = dy[ok]
    slope = float(np.sum(wy * dy))

    def omega(k):
        k = np.asarray(k, dtype=np.float64)
        return c * np.sum(wy * np.sin(np.multiply.outer(k, dy)), axis=-1) / slope

    ks = np.linspace(1e-3, np.pi / spacing, 2001)
    return omega, float(ks[np.argmax(omega(ks))])


def _downhill(f, k_lo, k_hi, target):
    """The root of ``f(k) = target`` on [k_lo, k_hi], where f rises (bisection to round-off)."""
    for _ in range(100):
        mid = 0.5 * (k_lo + k_hi)
        k_lo, k_hi = (mid, k_hi) if f(mid) < target else (k_lo, mid)
    return 0.5 * (k_lo + k_hi)


def sph_packet(band: SolidBand, polarization: str, omega0: float, center: float, width: float, amplitude: float):
    r"""A down-going packet of the SPH solid's own modes at frequency ``omega0``, in the free rows above
    the atoms: displacement :math:`u = A\cos(k_0(y - y_c))e^{-(y - y_c)^2/2w^2}` with
    :math:`\omega_{SPH}(k_0) = \omega_0` on the rising branch, velocity :math:`\hat v(k) = +i\omega(k)\hat u(k)`
    (every component travels down), and the stress and carried density that the SPH's own gradients
    of that displacement give (:meth:`sph.system.SPHSystem.fields`), with the internal energy the
    energy equation accumulates on the way there, :math:`e = \tfrac12\sigma:\varepsilon\,
    (\rho^\Sigma/\rho)^{1/2}/\rho` (:mod:`sph.system`): the state a wave in the SPH has.
    Sets it on ``band`` (ledger restarted); returns :math:`k_0`, or None if the SPH carries no wave of
    that frequency (``omega0`` above its largest).
    """
    p = band.p
    c = p.solid.c_l if polarization == "longitudinal" else p.solid.c_t
    omega, k_max = sph_dispersion(band.kernel, p.s, c)
    if omega0 >= float(omega(k_max)):
        return None
    k0 = _downhill(omega, 1e-9, k_max, omega0)
    comp = 1 if polarization == "longitudinal" else 0
    x, v, e, h = band._views(band.y)
    ys = band.Xs[:, 1]
    rows = np.unique(np.round(ys[band.free], 9))
    rows = rows[rows > band.lay.y_top]
    g = amplitude * np.cos(k0 * (rows - center)) * np.exp(-0.5 * ((rows - center) / width) ** 2)
    nfft = 2 * rows.size
    k = 2.0 * np.pi * np.fft.fftfreq(nfft, p.s)
    om = np.sign(k) * np.where(np.abs(k) < k_max, omega(np.abs(k)), omega(k_max))
    gv = np.fft.ifft(1j * om * np.fft.fft(g, nfft)).real[:rows.size]
    sel = band.free & (ys > band.lay.y_top)
    idx = np.searchsorted(rows, np.round(ys[sel], 9))
    u = np.zeros_like(x)
    u[sel, comp] = g[idx]
    # the SPH's gradient of u: evaluate the engine with u in place of the velocities
    probe = band.y.copy()
    band._views(probe)[1][:] = u
    grad = band.sph.fields(probe).grad_v  # grad[i, a, b] = d u_b / d x_a
    kap = band.kappa
    mu, K = p.solid.C66 / kap ** 2, p.solid.K2 / kap ** 2
    rho = p.solid.rho
    eps = 0.5 * (grad + np.swapaxes(grad, 1, 2))
    tr = np.trace(eps, axis1=1, axis2=2)
    S = 2.0 * mu * (eps - 0.5 * tr[:, None, None] * np.eye(2))
    rho_c = rho * np.exp(-tr)
    sigma = S - (K * (rho_c / rho - 1.0))[:, None, None] * np.eye(2)
    rho_sum = band.ms[0] * float(band.kernel(np.hypot(*np.meshgrid(np.arange(-4, 5) * p.s,
                                                                     np.arange(-4, 5) * p.s))).sum())
    e[sel] += 0.5 * np.einsum("iab,iab->i", sigma, eps)[sel] * np.sqrt(rho_sum / rho) / rho
    x[sel] += u[sel]
    v[sel, comp] = gv[idx]
    h[sel, :4] = S[sel].reshape(-1, 4)
    h[sel, 4] = rho_c[sel]
    band.restart()
    return k0


def md_packet(band: SolidBand, polarization: str, q0: float, center: float, width: float, amplitude: float):
    """Displacements and velocities (n, 2) of an up-going packet of lattice modes (module docstring)."""
    X = band.X
    d = band.p.solid.a * math.sqrt(3.0) / 2.0
    y_rows = np.unique(np.round(X[:, 1], 9))
    row = np.searchsorted(y_rows, np.round(X[:, 1], 9))
    g = amplitude * np.cos(q0 * (y_rows - center)) * np.exp(-0.5 * ((y_rows - center) / width) ** 2)
    nfft = 2 * y_rows.size
    q = 2.0 * np.pi * np.fft.fftfreq(nfft, d)
    omega = np.sign(q) * row_dispersion(band.pot, band.p.solid.a, polarization)(np.abs(q))
    gv = np.fft.ifft(-1j * omega * np.fft.fft(g, nfft)).real[:y_rows.size]
    comp = 1 if polarization == "longitudinal" else 0
    u, v = np.zeros_like(X), np.zeros_like(X)
    u[:, comp] = g[row]
    v[:, comp] = gv[row]
    return u, v


class Regions:
    """Energy above the rest state by region (module docstring), for a band at rest when made."""

    def __init__(self, band: SolidBand, guard: float = 0.0):
        self.band = band
        lay = band.lay
        self.site_rest = band.site_energies()
        self.e_rest = band._views(band.y)[2].copy()
        low = lay.y_top - lay.overlap - lay.ghost
        ya, ys = band.X[:, 1], band.Xs[:, 1]
        self.atoms = {"above": ya > lay.y_top, "band": (ya >= low) & (ya <= lay.y_top), "below": ya < low}
        sysm = ~band.boundary
        self.sph = {"above": sysm & (ys > lay.y_top + 1e-9), "band": sysm & (ys >= low - 1e-9) & (ys <= lay.y_top + 1e-9),
                    "below": sysm & (ys < low - 1e-9)}
        # guards: the last stretch before each end of the run's stage (outer top rows, the bottom coupling zone)
        w = guard
        top_end = band.Xs[band.boundary, 1].max() - band.p.boundary_rows * band.p.s
        bottom_end = lay.y_bottom + lay.overlap + lay.ghost
        self.atoms["guard"] = ya < bottom_end + w
        self.sph["guard"] = sysm & ((ys > top_end - w) | (ys < bottom_end + w))

    def energies(self) -> dict:
        b = self.band
        ea = 0.5 * b.mu * np.sum(b.v ** 2, axis=1) + b.site_energies() - self.site_rest
        _, v, e, _ = b._views(b.y)
        v = v.copy()
        v[b.Cidx] = b.slaved_velocities()
        es = 0.5 * b.alpha * b.ms * np.sum(v ** 2, axis=1) + b.beta * b.ms * (e - self.e_rest)
        return {k: float(ea[self.atoms[k]].sum() + es[self.sph[k]].sum()) for k in ("above", "band", "below", "guard")}


@dataclass(frozen=True)
class WaveResult:
    """Energy fractions of one packet and what they were measured from."""

    wavelength: float
    polarization: str
    direction: str
    R: float
    T: float
    A: float
    B: float
    incident: float
    time: float
    carried: bool

    def todict(self) -> dict:
        return dict(vars(self))


def wave_geometry(base: BandParams, wavelength: float, length: float = 16.0) -> BandParams:
    """Rows for a packet of ``wavelength`` [sigma] (envelope w = lambda): pure MD and the top SPH zone
    each ``length`` w (plus the coupling zones), so that the packets reach no end before the
    measurement (:func:`transmission` watches guards there)."""
    s = base.s
    w = wavelength
    band = base.overlap + base.ghost_rows
    return replace(base, md_rows=int(math.ceil(length * w / s)) + 2 * band, sph_rows=4,
                   sph_rows_top=int(math.ceil(length * w / s)) + 4)


def transmission(base: BandParams, wavelength: float, polarization: str, direction: str,
                 amplitude: float = 1e-4, band_tol: float = 3e-4, guard_tol: float = 1e-4,
                 every: int = 10, length: float = 16.0, atoms=NativeAtoms) -> WaveResult:
    """R, T, A, B of one packet (module docstring) through the top coupling zone of ``base``'s material.

    Runs until the band holds less than ``band_tol`` of the incident energy (after the packet's peak
    there), or until a packet reaches a guard (the last 2 w before an end: the top boundary rows or
    the bottom coupling zone) by more than ``guard_tol``: then ``carried`` is False (the packet did not pass
    in time).  ``length``: of the pure MD and of the top SPH zone, in envelope widths
    (:func:`wave_geometry`).  At a frequency above the SPH's largest no SPH packet exists: NaN row.
    ``atoms``: the band's engine for its atoms (:class:`coupling.solid_band.SolidBand`).
    """
    if polarization not in POLARIZATIONS:
        raise ValueError(f"polarization: must be one of {', '.join(POLARIZATIONS)}, got {polarization!r}")
    if direction not in DIRECTIONS:
        raise ValueError(f"direction: must be one of {', '.join(DIRECTIONS)}, got {direction!r}")
    p = wave_geometry(base, wavelength, length)
    band = SolidBand(p, atoms=atoms)
    try:
        return _transmit(band, p, wavelength, polarization, direction, amplitude, band_tol, guard_tol, every)
    finally:
        band.close()


def _transmit(band, p, wavelength, polarization, direction, amplitude, band_tol, guard_tol, every) -> WaveResult:
    """:func:`transmission` on the band built for it."""
    q0 = 2.0 * np.pi / wavelength
    w = wavelength
    lay = band.lay
    reg = Regions(band, guard=2.0 * w)  # the rest state's energies, before the packet
    if direction == "sph_to_md":
        omega0 = float(row_dispersion(p.potential, p.solid.a, polarization)(q0))
        if sph_packet(band, polarization, omega0, lay.y_top + 4.5 * w, w, amplitude) is None:
            nan = float("nan")
            return WaveResult(wavelength, polarization, direction, nan, nan, nan, nan, 0.0, 0.0, False)
    else:
        band.set_motion(*md_packet(band, polarization, q0, lay.y_top - lay.overlap - lay.ghost - 4.5 * w, w,
                                   amplitude))
    source, target = ("below", "above") if direction == "md_to_sph" else ("above", "below")
    incident = sum(reg.energies()[k] for k in ("above", "band", "below"))
    peak, guarded = 0.0, False
    while True:
        band.run(every)
        en = reg.energies()
        peak = max(peak, en["band"])
        guarded = en["guard"] > guard_tol * incident
        if guarded or (peak > 0.05 * incident and en["band"] < band_tol * incident):
            break
    f = 1.0 / incident
    return WaveResult(wavelength, polarization, direction, f * en[source], f * en[target], f * band.absorbed,
                      f * en["band"], float(incident), float(band.t), bool(peak > 0.05 * incident and not guarded))


def transmission_table(base: BandParams, wavelengths, polarizations=POLARIZATIONS, directions=DIRECTIONS,
                       progress=None, **options) -> list[WaveResult]:
    """:func:`transmission` for every wavelength [sigma], polarization and direction (in that nesting);
    ``progress(done, total)`` after each run."""
    runs = [(lam, pol, d) for lam in wavelengths for pol in polarizations for d in directions]
    out = []
    for k, (lam, pol, d) in enumerate(runs):
        out.append(transmission(base, lam, pol, d, **options))
        if progress is not None:
            progress(k + 1, len(runs))
    return out
