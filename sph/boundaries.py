r"""Boundary particles and channel geometries (section 4 and Figure 2 of the paper).

Walls are rows of *boundary particles* with individually programmed coordinates,
velocities and temperatures (:class:`sph.state.SPHState` fields ``boundary`` and
``kT_wall``).  They enter every pair sum like fluid particles, but

* they move with their prescribed constant velocity (no force acts on them);
* their energy is not integrated: at every evaluation it is set to
  :math:`e_b = e(\rho_b, kT_\mathrm{wall})` from the equation of state at the
  boundary particle's *observed* summation density (step 3 of the paper,
  :func:`boundary_energies`, or the inverse of the EOS temperature there), and
  their temperature in the conduction sum is
  :math:`kT_\mathrm{wall}` itself.

A bare wall halves the summation density of the fluid next to it, so the
boundary rows must fill a whole weight-function range.  :func:`channel` stacks
``ceil(2 dr/spacing)`` rows beyond each wall by default: then not only the fluid
but also every wall particle within range of the fluid sees a full range of
neighbours, so on the initial lattice all observed densities equal the bulk one
and a uniform fluid at the wall temperature is in exact mechanical equilibrium
(fluid accelerations 2e-16 with Lucy's function at dr = 2.5 spacings, against
6e-4 with the minimum of ``ceil(dr/spacing)`` rows, whose wall particles see
densities down to 0.99).

Where is the wall?  With these *fixed* values (the paper's rule, ``SPHParams(walls=
'fixed')``) a fluid particle sees the whole wall block at the wall's velocity and
temperature, as if the wall surface sat inside the block: a Couette flow or a
conduction profile fitted to the interior meets the wall values about half a spacing
behind the surface (0.47 spacings in ``examples/couette.toml``, Lucy's function at
dr = 2.5 spacings, 0.74 in ``examples/heat_conduction.toml``), which costs 1.4 % of the
wall speed in that 64-spacing channel.  The *extrapolated* rule
(``walls='extrapolated'``, Morris, Fox and Zhu 1997, section 3.2) puts the wall values
on the wall's geometric surface: in the pair of a fluid particle ``a`` at distance
:math:`d_a` in front of the surface and a wall particle ``B`` at depth :math:`d_B`
behind it, ``B`` carries the linear continuation of ``a``'s field through the wall
value, :math:`v_B = u_w - (d_B/d_a)(v_a - u_w)`, so the pair's differences are

.. math:: \mathbf v_a - \mathbf v_B = \beta_{aB}(\mathbf v_a - \mathbf u_w),\qquad
          T_a - T_B = \beta_{aB}(T_a - T_w),\qquad
          \beta_{aB} = \min\big(\beta_\max,\ 1 + d_B/d_a\big)

(:func:`wall_factors`; ``u_w`` and ``T_w`` are the wall particle's programmed velocity
and temperature).  A field linear in the distance from the wall with the wall value on
the surface is then continued exactly into the wall, and a fluid particle with a full
range of neighbours feels no viscous force and no heat flux divergence from it.  The
factor enters the difference terms that are linear in them: the one-step pair
viscosity (:mod:`sph.viscosity`; its heating :math:`\beta` times the pair's, the
fluid's half of the power :math:`-\beta(\mathbf v_a - \mathbf u_w)\cdot\mathbf F`
the pair dissipates, the other half going to the wall) and the conduction sum.  The
pressure forces, the compression work and the summation density keep the particles'
true positions and velocities.  ``beta_max`` only guards a fluid particle that comes
very close to the surface (:math:`\beta \to dr/d_a`); Morris, Fox and Zhu took 1.5,
which would cut the first row's pairs (:math:`\beta` up to 4 at dr = 2.5 spacings).  The
flows of ``examples/`` run stably at 0.95 of the stable-step estimate with it.

References
----------
1. J. P. Morris, P. J. Fox and Y. Zhu, J. Comput. Phys. 136, 214 (1997),
   doi:10.1006/jcph.1997.5776
"""


from __future__ import annotations

import math

import numpy as np
from numba import njit

from hybrid.core.box import Box
from hybrid.core.kernels import WeightFunction
from hybrid.core.neighbours import build_half_list

from .equations import summation_density
from .state import SPHState


@njit(cache=True)
def wall_contacts(boundary, start, jlist):
    """Boundary particles listed as a neighbour of some fluid particle (mask, shape (n,)).

    Only these reach the fluid; the material of the others (deeper wall rows, there
    only to complete their densities) is never evaluated.
    """
    n = boundary.shape[0]
    live = np.zeros(n, np.bool_)
    for i in range(n):
        for p in range(start[i], start[i + 1]):
            j = jlist[p]
            if boundary[i] != boundary[j]:
                live[i if boundary[i] else j] = True
    return live


#: The wall rules ``SPHParams.walls`` knows (module docstring).
WALL_RULES = ("fixed", "extrapolated")


@njit(cache=True)
def wall_factors(pstart, pj, pf, pd, planar, x, normal, surface, beta_max):
    r"""``(beta - 1) * pf`` for the fluid-wall pairs of a compact sub-list (module docstring).

    ``pstart``, ``pj``, ``pf``, ``pd``: pairs of a fluid particle and a wall particle
    with a surface (``planar`` True; :func:`sph.equations.pair_subset`), ``pd`` the
    separation of the row particle from its partner.  ``x`` positions, ``normal``
    (n, dim) and ``surface`` (n,) the wall planes of :class:`sph.state.SPHState`.  A
    fluid particle on or behind the surface gets ``beta_max``.  Running a difference
    term that is linear in the pair's difference on these factors adds the
    :math:`(\beta - 1)` times its plain value that makes the pair's difference
    :math:`\beta` times the plain one.
    """
    n, dim = x.shape
    out = np.empty(pf.shape[0])
    for i in range(n):
        for k in range(pstart[i], pstart[i + 1]):
            j = pj[k]
            w, sign = (i, -1.0) if planar[i] else (j, 1.0)
            depth = surface[w]
            front = 0.0  # n_w . (x_fluid - x_wall), from the listed (minimum-image) separation
            for a in range(dim):
                depth -= normal[w, a] * x[w, a]
                front += sign * normal[w, a] * pd[k, a]
            d_fluid = front - depth
            beta = beta_max
            if d_fluid > 0.0 and 1.0 + depth / d_fluid < beta_max:
                beta = 1.0 + depth / d_fluid
            out[k] = (beta - 1.0) * pf[k]
    return out


#: The rules :func:`boundary_energies` knows (``SPHParams.wall_energy``).
WALL_ENERGY_RULES = ("eos", "temperature")


def boundary_energies(eos, rho: np.ndarray, kT_wall: np.ndarray, rule: str = "eos") -> np.ndarray:
    r"""Energies of boundary particles at observed density ``rho`` and temperature ``kT_wall``.

    * ``'eos'``: step 3 of the paper, :math:`e_b = e(\rho_b, kT_\mathrm{wall})` from the
      equation of state's energy function;
    * ``'temperature'``: the :math:`e_b` with :math:`kT(\rho_b, e_b) = kT_\mathrm{wall}`,
      four Newton steps on the EOS temperature from the former.  For the paper's fits the
      two differ away from (1, 1) (the e-fit's slope in kT is 1.5, the inverse of the
      kT-fit's 0.7 is 1.43).  A boundary particle and a fluid particle at the same
      temperature then carry different pressures, and a linear temperature field heats
      the first fluid row (found by the coupling's patch test), so the coupled channel
      uses this rule for its walls and ghosts: all particles share one temperature scale.
      Newton starts from ``eos.energy`` moved into the EOS's fitted ``e_range`` (where it
      declares one), so the range check of ``eos.temperature`` sees converged energies
      only: the e-fit's steeper slope overshoots them (a ghost at kT = 1.425, e = 2.050, with the
      earlier range e in [1.18, 1.78], warned about e = 2.081).
    """
    rho = np.asarray(rho, dtype=np.float64)
    kT_wall = np.asarray(kT_wall, dtype=np.float64)
    e = np.asarray(eos.energy(rho, kT_wall), dtype=np.float64)
    if rule == "temperature":
        fitted = getattr(eos, "e_range", None)
        if fitted is not None:  # the starting point only: the range check then sees converged energies
            e = np.clip(e, *fitted)
        for _ in range(4):
            e = e + (kT_wall - eos.temperature(rho, e)) * eos.heat_capacity(rho, e)
    return e


def square_lattice(nx: int, ny: int, spacing: float, origin=(0.0, 0.0)) -> np.ndarray:
    """Sites ``origin + spacing (i + 1/2, j + 1/2)``, ``i < nx``, ``j < ny``; shape (nx ny, 2), rows first."""
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="xy")
    return np.column_stack([(i.ravel() + 0.5) * spacing + origin[0],
                            (j.ravel() + 0.5) * spacing + origin[1]])


def lattice_mass(kernel: WeightFunction, spacing: float, rho: float) -> float:
    r"""Mass that makes the summation density of an infinite square (cubic) lattice equal ``rho``.

    :math:`m = \rho / \sum_{\mathbf k} w(|\mathbf k|\,\Delta)` over lattice vectors
    (the origin, i.e. the self term, included).
    """
    dim = kernel.dim
    k = int(math.ceil(kernel.dr / spacing)) + 1
    n = 2 * k + 1
    grid = np.stack(np.meshgrid(*([np.arange(n) * spacing] * dim), indexing="ij"), -1).reshape(-1, dim)
    box = Box([n * spacing] * dim)
    n = grid.shape[0]
    nl = build_half_list(grid.copy(), box.lengths, box.periodic, kernel.dr)
    cap = max(1, nl[1].shape[0])
    rho1 = np.empty(n)
    summation_density(kernel.code, kernel.dr, kernel.norm, grid, np.ones(n), box.lengths, *nl, rho1,
                      np.empty(n + 1, np.int64), np.empty(cap, np.int64), np.empty(cap),
                      np.empty((cap, dim)), grid, False, np.empty((1, dim, dim)))
    return float(rho / rho1[0])


def channel(kernel: WeightFunction, nx: int, ny: int, spacing: float, rho: float, e: float,
            kT_bottom: float, kT_top: float, u_bottom: float = 0.0, u_top: float = 0.0,
            wall_rows: int | None = None, rho_bottom: float | None = None,
            rho_top: float | None = None) -> SPHState:
    r"""A 2D channel: ``nx`` x ``ny`` fluid particles between two walls, periodic along x.

    Fluid sites fill ``wall_rows * spacing <= y < (wall_rows + ny) * spacing`` on a
    square lattice; ``wall_rows`` boundary rows lie below and above (default
    ``ceil(2 dr/spacing)``, see the module docstring; at least ``ceil(dr/spacing)``).  The
    bottom (top) wall moves along x at ``u_bottom`` (``u_top``) and is held at
    ``kT_bottom`` (``kT_top``).  The box is ``Box([nx s, (ny + 2 wall_rows) s],
    periodic=[True, False])``; the fluid's walls are at ``y = wall_rows s`` and
    ``y = (wall_rows + ny) s``, the wall particles' surfaces (``SPHState.wall_normal``,
    ``wall_surface``, for ``SPHParams(walls='extrapolated')``).  The masses are :func:`lattice_mass`, so the initial
    density is ``rho`` in the fluid and ``rho_bottom`` (``rho_top``) in the walls;
    the fluid starts at rest with energy ``e``.

    The wall pressure is :math:`P(\rho_b, kT_\mathrm{wall})` at the walls' observed
    density, so walls at different temperatures balance the fluid only if their
    densities differ too: for an ideal gas in steady conduction, :math:`\rho_b =
    P/kT_\mathrm{wall}` with the fluid's pressure ``P``.  With equal wall densities the
    colder wall pushes less and fluid particles sink into it until its observed
    density has risen enough.

    Parameters
    ----------
    kernel : WeightFunction
        Two-dimensional weight function.
    nx, ny : int
        Fluid particles per row and rows.
    spacing : float
        Lattice spacing.
    rho, e : float
        Initial fluid density and specific energy.
    kT_bottom, kT_top : float
        Wall temperatures.
    u_bottom, u_top : float
        Wall velocities along x.
    wall_rows : int, optional
        Boundary rows per wall (default ``ceil(2 dr/spacing)``, at least ``ceil(dr/spacing)``).
    rho_bottom, rho_top : float, optional
        Lattice densities of the walls (default ``rho``).
    """
    if kernel.dim != 2:
        raise ValueError(f"kernel.dim: must be 2 for a channel, got {kernel.dim}")
    for key, val in (("nx", nx), ("ny", ny)):
        if not (isinstance(val, (int, np.integer)) and val >= 1):
            raise ValueError(f"{key}: must be an integer >= 1, got {val!r}")
    rho_bottom = rho if rho_bottom is None else rho_bottom
    rho_top = rho if rho_top is None else rho_top
    for key, val in (("spacing", spacing), ("rho", rho), ("kT_bottom", kT_bottom), ("kT_top", kT_top),
                     ("rho_bottom", rho_bottom), ("rho_top", rho_top)):
        if not (np.isfinite(val) and val > 0):
            raise ValueError(f"{key}: must be finite and > 0, got {val}")
    need = int(math.ceil(kernel.dr / spacing - 1e-12))
    rows = int(math.ceil(2.0 * kernel.dr / spacing - 1e-12)) if wall_rows is None else int(wall_rows)
    if rows < need:
        raise ValueError(f"wall_rows: must be >= ceil(dr/spacing) = {need} to fill a weight-function "
                         f"range, got {rows}")
    if nx * spacing < kernel.dr:
        raise ValueError(f"nx: periodic width nx*spacing = {nx * spacing:g} must be >= dr = {kernel.dr:g}")
    bottom = square_lattice(nx, rows, spacing)
    fluid = square_lattice(nx, ny, spacing, (0.0, rows * spacing))
    top = square_lattice(nx, rows, spacing, (0.0, (rows + ny) * spacing))
    x = np.vstack([fluid, bottom, top])
    n_f, n_w = fluid.shape[0], bottom.shape[0]
    v = np.zeros_like(x)
    v[n_f:n_f + n_w, 0] = u_bottom
    v[n_f + n_w:, 0] = u_top
    boundary = np.zeros(x.shape[0], np.bool_)
    boundary[n_f:] = True
    kT_wall = np.full(x.shape[0], np.nan)
    kT_wall[n_f:n_f + n_w] = kT_bottom
    kT_wall[n_f + n_w:] = kT_top
    box = Box([nx * spacing, (ny + 2 * rows) * spacing], periodic=[True, False])
    m = np.empty(x.shape[0])
    for sl, density in ((slice(0, n_f), rho), (slice(n_f, n_f + n_w), rho_bottom),
                        (slice(n_f + n_w, None), rho_top)):
        m[sl] = lattice_mass(kernel, spacing, density)
    normal = np.zeros_like(x)
    normal[n_f:n_f + n_w, 1] = 1.0
    normal[n_f + n_w:, 1] = -1.0
    surface = np.zeros(x.shape[0])
    surface[n_f:n_f + n_w] = rows * spacing
    surface[n_f + n_w:] = -(rows + ny) * spacing
    return SPHState(x, v, np.full(x.shape[0], float(e)), m, box, boundary, kT_wall,
                    wall_normal=normal, wall_surface=surface)
