"""Runs that ``tests/test_mpi.py`` starts under ``mpirun -np K``: rank 0 prints one JSON object.

``python tests/mpi_runs.py channel '{"style": "lepton", ...}'``: a coupled channel with a
LAMMPS MD zone, its ledger rows after a short run.
"""

import json
import sys
from functools import partial

import numpy as np


def channel(opts: dict) -> dict:
    from coupling.channel import ChannelParams, CoupledChannel
    from coupling.md_zone import MDZone, OuterWall
    from coupling.walls import BoundaryForce
    from hybrid.lammps.zone import LammpsZone

    bf = BoundaryForce(opts["d_max"], np.array(opts["F"]))
    p = ChannelParams(nx=8, md_height=11.0, buffer=2.5, sph_rows=8, dr=2.5, window=1.0,
                      outer=OuterWall(**opts["outer"]), kT_top=0.9, u_top=0.5)
    zone = MDZone if opts["engine"] == "native" else partial(LammpsZone, style=opts["style"])
    ch = CoupledChannel(p, bf, thermalize=opts["thermalize"], md_zone=zone)
    try:
        ch.run(opts["steps"])
        out = {k: np.asarray(v).tolist() for k, v in ch.ledger.as_dict().items()}
        out["balance"] = ch.balance()
        out["residual_md"] = ch.ledger.residuals()["md"].tolist()
    finally:
        ch.close()
    return out


if __name__ == "__main__":
    from hybrid.lammps.parallel import run_as_root

    kind, opts = sys.argv[1], json.loads(sys.argv[2])
    result = run_as_root({"channel": channel}[kind], opts)
    if isinstance(result, dict):
        print(json.dumps(result))
