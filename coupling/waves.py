r"""Wave transmission through the solid handshake: reflected, transmitted and absorbed energy.

A packet of plane waves at normal incidence, longitudinal (displacement along y) or transverse
(along x), meets the top coupling zone of a :class:`coupling.solid_band.SolidBand` at kT = 0:

* **MD -> SPH**: launched in the pure MD as a packet of the crystal's own lattice modes moving up,
  :math:`u_j = A\cos(q_0(y_j - y_c))\,e^{-(y_j - y_c)^2/2w^2}` on atom row ``j``, with the velocity
  that makes every Fourier component travel up, :math:`\hat v(q) = -i\,\omega(q)\,\hat u(q)`
  (:math:`\omega` odd in q) and :math:`\omega(q)` the rows' dispersion (:func:`row_dispersion`),
  so no part of it moves down;
* **SPH -> MD**: launched by the top boundary rows (the seed's programmed particles), velocity
  :math:`v_b(t) = A\omega_0\sin(\omega_0(t - t_0))\,e^{-(t - t_0)^2/2\tau^2}`, :math:`\tau = w/c`,
  at the crystal's frequency :math:`\omega_0 = \omega(q_0)`: a one-way packet whose energy is the
  drive's booked work.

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

from .solid_band import BandParams, SolidBand

POLARIZATIONS = ("longitudinal", "transverse")
DIRECTIONS = ("md_to_sph", "sph_to_md")


def row_dispersion(band: SolidBand, polarization: str):
    r"""Angular frequency :math:`\omega(q)` of the crystal's rows moving rigidly (wave vector along y).

    Harmonic lattice sums over the potential's bonds :math:`\mathbf b` from one atom (m = 1):
    :math:`\omega^2 = \sum_{\mathbf b} D_{\alpha\alpha}(\mathbf b)\,(1 - \cos q b_y)`, with the bond's
    force-constant tensor :math:`D = \phi''\hat b\hat b + (\phi'/b)(I - \hat b\hat b)` and
    :math:`\alpha` = y (longitudinal) or x (transverse).  Returns a vectorised function of q.
    """
    pot, a = band.pot, band.p.solid.a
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
        w2 = np.sum(D[None, :] * (1.0 - np.cos(np.multiply.outer(q, by))), axis=-1)
        return np.sqrt(np.maximum(w2, 0.0))

    return omega


def md_packet(band: SolidBand, polarization: str, q0: float, center: float, width: float, amplitude: float):
    """Displacements and velocities (n, 2) of an up-going packet of lattice modes (module docstring)."""
    X = band.X
    d = band.p.solid.a * math.sqrt(3.0) / 2.0
    y_rows = np.unique(np.round(X[:, 1], 9))
    row = np.searchsorted(y_rows, np.round(X[:, 1], 9))
    g = amplitude * np.cos(q0 * (y_rows - center)) * np.exp(-0.5 * ((y_rows - center) / width) ** 2)
    nfft = 2 * y_rows.size
    q = 2.0 * np.pi * np.fft.fftfreq(nfft, d)
    omega = np.sign(q) * row_dispersion(band, polarization)(np.abs(q))
    gv = np.fft.ifft(-1j * omega * np.fft.fft(g, nfft)).real[:y_rows.size]
    comp = 1 if polarization == "longitudinal" else 0
    u, v = np.zeros_like(X), np.zeros_like(X)
    u[:, comp] = g[row]
    v[:, comp] = gv[row]
    return u, v


class Regions:
    """Energy above the rest state by region (module docstring), for a band at rest when made."""

    def __init__(self, band: SolidBand):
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

    def energies(self) -> dict:
        b = self.band
        ea = 0.5 * b.mu * np.sum(b.v ** 2, axis=1) + b.site_energies() - self.site_rest
        _, v, e, _ = b._views(b.y)
        v = v.copy()
        v[b.Cidx] = b.slaved_velocities()
        es = 0.5 * b.alpha * b.ms * np.sum(v ** 2, axis=1) + b.beta * b.ms * (e - self.e_rest)
        return {k: float(ea[self.atoms[k]].sum() + es[self.sph[k]].sum()) for k in ("above", "band", "below")}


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


def wave_geometry(base: BandParams, wavelength: float) -> BandParams:
    """Rows for a packet of ``wavelength`` [sigma] (envelope w = lambda): pure MD 12 w + two coupling
    zones long, the top SPH zone 10 w, so that nothing re-enters the band before the measurement."""
    s = base.s
    w = wavelength
    band = base.overlap + base.ghost_rows
    return replace(base, md_rows=int(math.ceil(12 * w / s)) + 2 * band, sph_rows=4,
                   sph_rows_top=int(math.ceil(10 * w / s)) + 4)


def transmission(base: BandParams, wavelength: float, polarization: str, direction: str,
                 amplitude: float = 1e-4, band_tol: float = 1e-4, max_time: float | None = None,
                 every: int = 10) -> WaveResult:
    """R, T, A, B of one packet (module docstring) through the top coupling zone of ``base``'s material."""
    if polarization not in POLARIZATIONS:
        raise ValueError(f"polarization: must be one of {', '.join(POLARIZATIONS)}, got {polarization!r}")
    if direction not in DIRECTIONS:
        raise ValueError(f"direction: must be one of {', '.join(DIRECTIONS)}, got {direction!r}")
    p = wave_geometry(base, wavelength)
    q0 = 2.0 * np.pi / wavelength
    w = wavelength
    c = p.solid.c_l if polarization == "longitudinal" else p.solid.c_t
    comp = 1 if polarization == "longitudinal" else 0
    if direction == "sph_to_md":
        probe = SolidBand(p)
        omega0 = float(row_dispersion(probe, polarization)(q0))
        tau = w / c
        t0 = 4.0 * tau

        def drive(t):
            top = np.zeros(2)
            if t < 2.0 * t0:
                top[comp] = -amplitude * omega0 * math.sin(omega0 * (t - t0)) * math.exp(-0.5 * ((t - t0) / tau) ** 2)
            return np.zeros(2), top

        band = SolidBand(p, drive=drive)
    else:
        band = SolidBand(p)
    reg = Regions(band)
    if direction == "md_to_sph":
        lay = band.lay
        center = lay.y_top - lay.overlap - lay.ghost - 4.0 * w
        u, v = md_packet(band, polarization, q0, center, w, amplitude)
        band.set_motion(u, v)
    source, target = ("below", "above") if direction == "md_to_sph" else ("above", "below")
    Dt = p.dt * p.substeps
    lay = band.lay
    t_end = max_time if max_time is not None else 8.0 * (8.0 * w + lay.overlap + lay.ghost) / c
    peak = 0.0
    incident = band.energy()["total"] - band.E0 if direction == "md_to_sph" else 0.0
    if direction == "md_to_sph":
        incident = sum(reg.energies().values())
    while band.t < t_end:
        band.run(every)
        en = reg.energies()
        if direction == "sph_to_md":
            incident = band.work
        peak = max(peak, en["band"])
        if peak > 0.05 * incident > 0 and en["band"] < band_tol * incident:
            break
    en = reg.energies()
    A = band.absorbed
    carried = peak > 0.05 * incident > 0
    frac = (lambda x: x / incident) if incident > 0 else (lambda x: float("nan"))
    return WaveResult(wavelength, polarization, direction, frac(en[source]), frac(en[target]), frac(A),
                      frac(en["band"]), float(incident), float(band.t), bool(carried and band.t < t_end))
