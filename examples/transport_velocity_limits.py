"""What limits the transport velocity (SPHParams(shifting='transport-velocity')) on the flows' lattices.

The shift of a background pressure p_s acting for tau is the lattice force of a pressure p_s
times tau/rho (sph.equations.transport_velocity).  Two numbers per lattice decide what it can do
(hybrid.validation_claims.shift_fastest_rate and shift_stretched_share):

* its fastest rate: the largest eigenvalue lambda_1 of d(shift)/dx on the lattice at rest, per
  unit tau p_s / rho.  RK4 is stable for lambda_1 tau p_s dt / rho < 2.785, so the long-wave
  strain of the lattice relaxes at most like a diffusion with D = tau p_s (G/P) / rho <=
  2.785 (G/P) / (lambda_1 dt), G/P the lattice's shear modulus over the pressure (its long-wave
  part of the same sums: 0.085 for Lucy at 2.5 spacings, 0.016 for the hexagonal cusp lattice at
  4, ``hybrid validate physics --only 'shear_modulus_*'``);
* its error on a stretched lattice: rows stretched (density 1/(1 + 0.3 cos k y0), 128 rows, one
  wave, 8 columns) but columns not, as in a stratified layer: the largest shift over
  tau p_s |grad rho|/rho^2 (zero in the continuum limit, but a zeroth-order lattice error).

Prints both and D_max for the time steps of couette.toml (0.46) and the Rayleigh-Benard cases (0.9).
Usage: ``python examples/transport_velocity_limits.py`` (one core: about 20 s).
"""

from __future__ import annotations

from hybrid.validation_claims import shift_fastest_rate, shift_stretched_share

CASES = (("lucy", 2.5, "square", 0.085, 0.46, "couette.toml"),
         ("cusp", 4.0, "hexagonal", 0.016, 0.9, "rayleigh_benard_onset_*.toml"))
RK4_REAL_LIMIT = 2.785


def main() -> None:
    print("| weight function, lattice | lambda_1 per tau p_s/rho | stretched-lattice share | dt | "
          "D_max = 2.785 (G/P)/(lambda_1 dt) |")
    print("|---|---|---|---|---|")
    for name, dr, kind, g_over_p, dt, case in CASES:
        lam = shift_fastest_rate(name, dr, kind)
        print(f"| {name}, dr = {dr}, {kind} | {lam:.3f} | {shift_stretched_share(name, dr, kind):.3f} | "
              f"{dt} ({case}) | {RK4_REAL_LIMIT * g_over_p / (lam * dt):.3f} |")


if __name__ == "__main__":
    main()
