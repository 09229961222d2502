"""The README's comparison of damping variants of the solid handshake (R, T of MD -> SPH packets).

    python examples/solid_handshake_alternatives.py      # about 6 min on 2 cores

Variants (coupling.solid_band.BandParams options): no damping, damping of the fine scale alone
(the coarse hat fit not low-passed), the default, and twice the default damping rate.
"""

from hybrid.handshake import VARIANT_PACKETS, alternatives


def main():
    res = alternatives()
    print("variant            " + "  ".join(f"{lam} s {pol[:5]}: R / T [%]" for lam, pol in VARIANT_PACKETS))
    for name, rows in res.items():
        cells = [f"{100 * rows[f'{lam}_{pol}']['R']:6.2f} / {100 * rows[f'{lam}_{pol}']['T']:6.2f}"
                 for lam, pol in VARIANT_PACKETS]
        print(f"{name:18s} " + "        ".join(cells))


if __name__ == "__main__":
    main()
