r"""The MD/SPH handshake: a channel whose lower part is atoms and whose upper part is SPH.

Geometry (2D, periodic in x with width :math:`l_x`; :mod:`coupling.channel`).  The MD
zone fills :math:`0 \le y \le y_e`; the SPH fluid fills :math:`y_I \le y \le y_{top}`.
They overlap in the **band** :math:`[y_I - n_g s,\ y_e]`.  Below the interface
:math:`y_I` the band holds :math:`n_g = \lceil 2\,dr/s\rceil` rows of SPH *ghost*
particles inside the MD; above it the MD *buffer* :math:`[y_I, y_e]`, at least one
potential range :math:`\sigma` wide.  The band is therefore at least
:math:`2\,dr + \sigma` wide.

**MD -> SPH: fields sampled with the SPH's own weight function.**  Every
``sample_every`` MD steps each ghost :math:`g` takes a sample
(:mod:`coupling.sampling`) with :math:`w_{ga} = w(|\mathbf x_g - \mathbf x_a|)`:

.. math::
    \rho_g = \sum_a m w_{ga},\qquad \rho_g\mathbf u_g = \sum_a m w_{ga}\mathbf v_a,\qquad
    kT_g = \frac{\sum_a m w_{ga}v_a^2 - |\sum_a m w_{ga}\mathbf v_a|^2/\rho_g}
                {d\,(\sum_a w_{ga} - \sum_a w_{ga}^2/\sum_a w_{ga})}.

The stress :math:`\sigma_g = -\sum_a w_{ga}[m\mathbf c_a\mathbf c_a + W_a]` and the heat
flux are sampled too (diagnostics).  The samples enter an exponential moving average of
time constant ``window`` (:math:`\tau_w`).  Its length follows from the measured noise:
the window average has variance :math:`\sigma_1^2\tau_{int}/\tau_w`, where
:math:`\sigma_1` is the spread of one coupling interval's sample and :math:`\tau_{int}`
its integrated correlation time (``examples/coupled_equilibrium.py`` measures both).  The
ghost carries :math:`\mathbf u_g`, :math:`kT_g`, and the energy that inverts the EOS
temperature at its summation density.  Its mass is :math:`m\rho_g/\rho^{kin}`, so its
summation density is the MD's.  The ghost rows move with the row-mean MD velocity,
along x and (default ``ghost_rows='follow'``) along y, relaxing slowly to their lattice
heights.  Rows held at fixed heights are a rigid wall to the fluid's normal motion: a
compression pulse then reflects 30-52% of its energy.

**SPH -> MD: fluxes, handed over as equal and opposite pair exchanges** (Flekkoy, Wagner
and Feder [1]).  One RK4 step of the SPH (:mod:`coupling.sph_zone`) books what the
fluid-ghost pairs gave the fluid,

.. math::
    \mathbf P_{G\to F} = \int_t^{t+h}\sum_{i\in F, j\in G} m_i m_j
        [(\sigma/\rho^2)_i + (\sigma/\rho^2)_j]\cdot\nabla_i w_{ij}\,dt,\qquad
    E_{G\to F} = \int_t^{t+h}\sum_{i\in F} m_i(\mathbf v_i\cdot\dot{\mathbf v}_i^{G}
        + \dot e_i^{G})\,dt,

the SPH's discrete :math:`\oint\sigma\cdot\mathbf n` and
:math:`\oint(\sigma\cdot\mathbf v - \mathbf Q)\cdot\mathbf n` over the interface.  The MD
buffer then receives exactly the opposite (:func:`coupling.md_zone.exchange_kick`).  The
continuum drives only the mean motion: every buffer atom gets the same velocity
:math:`\Delta\mathbf P/M_B`, where
:math:`\Delta\mathbf P = -\mathbf P_{G\to F} - \mathbf I_{edge}` also hands back the impulse
of the band edge.  The thermal part is a local thermostat, a rescale of the buffer's
peculiar velocities by :math:`\lambda^2 = 1 + (\Delta E - \Delta K_{mean})/K_{th}` with
:math:`\Delta E = -E_{G\to F}`.  It adds exactly the heat the SPH took up as internal
energy through its conduction terms.  Nothing is lost: the exchange is opposite by
construction, and the ledger checks, to round-off, that each zone's measured totals
changed by what was booked, and that the totals it accumulates match a recount from the
particles (:mod:`coupling.ledger`).

**The band edge** :math:`y_e` (:mod:`coupling.walls`): atoms that cross it have their normal
velocity reversed (the position is left as it is, see :mod:`coupling.md_zone`) and feel
a boundary force :math:`F_b(d)` that replaces their missing neighbours.  It starts as the
mean-field force :math:`2\rho\int_d g(r)(-\phi')\sqrt{r^2 - d^2}\,dr` from the MD's
:math:`g(r)` and is refined in an MD slab until the density near the edge is flat.  The
measured dip falls from 0.42 of the bulk at contact (with +-18% layering) to within 7%
at contact and the noise beyond.  A slow piston moves :math:`y_e` so that the MD zone's
fixed atom count carries the SPH pressure with a uniform buffer, and its work is taken
out by the same thermostat.  The buffer must hold at least 20 atoms.

**SPH viscosity.**  The channel uses the SPH's one-step pair form of the viscous force
(``viscosity='pair'``).  With the paper's two-step stress the SPH rows of a Couette flow
pair up (the odd-even mode) and slip at walls, and the measured SPH viscosity came out
18% above its input.

**Time steps.**  MD ``dt = 0.002``; SPH and coupling step :math:`h = k\,dt` with
``k = 40``.  The SPH's explicit conduction limits it to :math:`h \lesssim 0.06\,dr^2\rho
c_v/\kappa \approx 0.08`, forty MD steps, so the per-coupling-step Python work is spread
over forty compiled MD steps.

**The solid handshake** (:mod:`coupling.solid_band`, :mod:`coupling.bridging`; issue 15) is a
separate scheme for crystals: a band of atoms between two coarse SPH elastic solids joined by the
bridging domain (blended energies, kernel-averaged velocity constraints, damping of what the SPH
cannot carry), with its patch tests (:mod:`coupling.patch`) and wave-transmission measurements
(:mod:`coupling.waves`).  The README's section "Solid handshake" has its figures.

References
----------
1. E. G. Flekkoy, G. Wagner and J. Feder, Europhys. Lett. 52, 271 (2000),
   doi:10.1209/epl/i2000-00434-8
2. T. Werder, J. H. Walther and P. Koumoutsakos, J. Comput. Phys. 205, 373 (2005),
   doi:10.1016/j.jcp.2004.11.019
3. R. Delgado-Buscalioni and P. V. Coveney, Phys. Rev. E 67, 046704 (2003),
   doi:10.1103/PhysRevE.67.046704
"""

from .channel import MD_TRANSPORT, ChannelParams, CoupledChannel, md_transport
from .ledger import Ledger
from .md_zone import MDZone, OuterWall
from .sph_zone import SPHZone
from .walls import BoundaryForce, fit_boundary_force
from .solid_band import BandParams, SolidBand, SolidData, cold_solid

__all__ = ["MD_TRANSPORT", "ChannelParams", "CoupledChannel", "md_transport", "Ledger", "MDZone",
           "OuterWall", "SPHZone", "BoundaryForce", "fit_boundary_force", "BandParams", "SolidBand", "SolidData",
           "cold_solid"]
