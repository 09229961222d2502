"""Runs that ``tests/test_mpi.py`` starts under ``mpirun -np K``: rank 0 prints one JSON object.

``python tests/mpi_runs.py channel '{"style": "lepton", ...}'``: a coupled channel with a
LAMMPS MD zone, its ledger rows after a short run.

``python tests/mpi_runs.py heat '{"seeds": [...], ...}'``: independent replicas of a small
coupled-heat channel (diffuse hot wall), each one's observables and ledger balance.

``python tests/mpi_runs.py solid '{"engine": "lammps", "style": "lepton", "steps": 20}'``: a solid
handshake band at kT = 0 with a longitudinal packet in its pure MD, its state and ledger after a
short run; and one seed of the quick coupled crack at kT = 0, its rows and last atom positions.
"""

import json
import sys
from functools import partial

import numpy as np


def _edge_and_zone(opts: dict):
    """The edge force of ``opts`` and the MD zone of its engine (LAMMPS with its ``style``)."""
    from coupling.md_zone import MDZone
    from coupling.walls import BoundaryForce
    from hybrid.lammps.zone import LammpsZone

    bf = BoundaryForce(opts["d_max"], np.array(opts["F"]))
    if opts["engine"] == "native":
        return bf, MDZone
    return bf, partial(LammpsZone, style=opts["style"]) if "style" in opts else LammpsZone


def channel(opts: dict) -> dict:
    from coupling.channel import ChannelParams, CoupledChannel
    from coupling.md_zone import OuterWall

    bf, zone = _edge_and_zone(opts)
    p = ChannelParams(nx=8, md_height=11.0, buffer=2.5, sph_rows=8, dr=2.5, window=1.0,
                      outer=OuterWall(**opts["outer"]), kT_top=0.9, u_top=0.5)
    ch = CoupledChannel(p, bf, thermalize=opts["thermalize"], md_zone=zone)
    try:
        ch.run(opts["steps"])
        out = {k: np.asarray(v).tolist() for k, v in ch.ledger.as_dict().items()}
        out["balance"] = ch.balance()
        out["residual_md"] = ch.ledger.residuals()["md"].tolist()
    finally:
        ch.close()
    return out


def heat(opts: dict) -> dict:
    """Replicas (one per seed of ``opts["seeds"]``) of ``hybrid demo coupled-heat``'s channel
    (:class:`coupling.experiments.HeatDemo`: diffuse wall at kT 1.2, SPH wall at 0.8), ``nx``
    columns wide: each thermalised for ``thermalize`` steps, then ``blocks`` x ``block_time``
    coupled (:func:`coupling.experiments.run_blocks`).  Per replica, averaged over the blocks:
    the MD temperature in the hot wall's layer ``y < d_max + 1`` and in the interior up to
    ``y_I`` (the demo's fit range), the SPH fluid's, the heat flux out at the cold wall, and
    the ledger's largest violation (:meth:`coupling.channel.CoupledChannel.balance`).

    ``resume_after`` (optional, a number of blocks): after them the channel's state (what a
    checkpoint saves, :meth:`CoupledChannel.get_state`) goes into a channel built afresh
    (:meth:`CoupledChannel.restored`, a new LAMMPS instance and decomposition), which runs
    the remaining blocks."""
    from coupling.channel import ChannelParams, CoupledChannel
    from coupling.experiments import HeatDemo, run_blocks
    from hybrid.core.progress import progress_bar

    bf, zone = _edge_and_zone(opts)
    out = {k: [] for k in ("kT_wall", "kT_md", "kT_sph", "Q_cold", "balance")}
    for seed in opts["seeds"]:
        p = ChannelParams(nx=opts["nx"], md_height=11.0, buffer=2.5, sph_rows=8, seed=seed)
        demo = HeatDemo(channel=p, warmup=0.0, blocks=opts["blocks"], block_time=opts["block_time"])
        bar, done = progress_bar(enabled=False), []
        ch = CoupledChannel(demo.channel, bf, thermalize=opts["thermalize"], md_zone=zone)
        try:
            begin = ch.steps
            if opts.get("resume_after"):
                run_blocks(ch, opts["resume_after"], demo.block_time, bar, done=done)
                state = ch.get_state()
                ch.close()
                ch = CoupledChannel.restored(demo.channel, bf, state, md_zone=zone)
            res = run_blocks(ch, demo.blocks, demo.block_time, bar, done=done, begin=begin)
            out["balance"].append(max(ch.balance().values()))
        finally:
            ch.close()
        y, kT = res["md"]["y"], res["md"]["kT"].mean(axis=0)
        out["kT_wall"].append(np.nanmean(kT[y < bf.d_max + 1.0]))
        out["kT_md"].append(np.nanmean(kT[(y >= bf.d_max + 1.0) & (y <= p.y_interface)]))
        out["kT_sph"].append(np.nanmean(res["sph"]["kT"]))
        out["Q_cold"].append(res["flux"]["wall"][:, 2].mean())
    return {k: [float(v) for v in vals] for k, vals in out.items()}


def band(opts: dict) -> dict:
    """:class:`coupling.solid_band.SolidBand` (Holian-LJ, kT = 0, the small band of
    ``tests/test_solid_handshake.py``) with a packet of wavelength 4 s, amplitude 1e-4, in its pure MD below
    the top coupling zone, run ``steps`` SPH steps with the native atoms or LAMMPS's (``style``): atom and
    SPH positions, the atoms' velocities, the ledger and the energies."""
    from coupling.solid_band import BandParams, SolidBand, cold_solid
    from coupling.waves import md_packet
    from md.potentials import make_potential

    pot = make_potential("holian-lj")
    p = BandParams(pot, cold_solid(pot), md_rows=8, sph_rows=4)
    if opts["engine"] == "native":
        b = SolidBand(p)
    else:
        from hybrid.lammps.band import LammpsBand

        b = SolidBand(p, atoms=LammpsBand(opts.get("style", "lepton")))
    try:
        lay, w = b.lay, 4 * p.s
        b.set_motion(*md_packet(b, "longitudinal", 2 * np.pi / w, lay.y_top - lay.overlap - lay.ghost - 1.5 * w,
                                w, 1e-4))
        e0 = b.energy()
        b.run(opts["steps"])
        out = {"x": b.x.tolist(), "v": b.v.tolist(), "y": b.y.tolist(), "ledger": b.ledger(), "energy": b.energy(),
               "energy0": e0, "atoms": len(b.x), "coupled": int(b.coupled.sum())}
    finally:
        b.close()
    return out


def _band_atoms(opts: dict):
    from coupling.solid_band import NativeAtoms

    if opts["engine"] == "native":
        return NativeAtoms
    from hybrid.lammps.band import LammpsBand

    return LammpsBand(opts.get("style", "lepton"))


def patch(opts: dict) -> dict:
    """:func:`coupling.patch.patch_forces` of the small band of :func:`band` under a uniform uniaxial strain
    and a shear of 1e-7, each relative to sigma L_x."""
    from coupling.patch import patch_forces, strain_tensor
    from coupling.solid_band import BandParams, SolidBand, cold_solid
    from md.potentials import make_potential

    pot = make_potential("holian-lj")
    p = BandParams(pot, cold_solid(pot), md_rows=8, sph_rows=4)
    out = {}
    for mode in ("uniaxial", "shear"):
        b = SolidBand(p, strain=strain_tensor(mode, 1e-7), atoms=_band_atoms(opts))
        try:
            out[mode] = patch_forces(b, mode, 1e-7)
        finally:
            b.close()
    return out


def crack(opts: dict) -> dict:
    """Seed 0 of ``hybrid demo coupled-crack --quick --kT 0`` at half its length (30 sigma, crack 10), to strain
    ``opts["max_strain"]`` (its band: the seed crack's cut pairs, free ends, the grips' drive) with the engine
    ``opts["engine"]``: its rows (ledger included), the atoms' last positions and the band's total energy.
    ``resume_after`` (optional, samples): after them the seed's state (what a checkpoint saves,
    :meth:`hybrid.coupled_crack.CoupledSeedRun.get_state`) goes into a seed built afresh (a new LAMMPS
    instance), which runs on to the end."""
    from hybrid.coupled_crack import CoupledCrackParams, CoupledSeedRun, prepare
    from hybrid.crack import CrackParams

    p = CrackParams(height=90.0, length=30.0, crack_length=10.0, strain_rate=1e-3, seeds=1, kT=0.0,
                    max_strain=opts["max_strain"], engine=opts["engine"])
    cp = CoupledCrackParams(p, band=32.0)
    geo = prepare(cp)[2]
    run = CoupledSeedRun(cp, geo, 0)
    if opts.get("resume_after"):
        try:
            for _ in range(opts["resume_after"]):
                run.advance()
            state = run.get_state()
        finally:
            run.band.close()
        run = CoupledSeedRun(cp, geo, 0)
        run.set_state(state)
    try:
        r = run.run()
        energy = run.band.energy()["total"]
    finally:
        run.band.close()
    out = {k: np.asarray(r[k]).tolist() for k in ("t", "strain", "stress", "work", "dE", "absorbed", "delta_int",
                                                   "residual")}
    out.update(final_x=np.asarray(r["final_x"]).tolist(), atoms=int(r["atoms"]), ledger_rel=float(r["ledger_rel"]),
               energy=energy)
    return out


def solid(opts: dict) -> dict:
    """:func:`band`, :func:`patch` and :func:`crack` in one process (one mpirun start)."""
    return {"band": band(opts), "patch": patch(opts), "crack": crack(opts)}


if __name__ == "__main__":
    from hybrid.lammps.parallel import run_as_root

    kind, opts = sys.argv[1], json.loads(sys.argv[2])
    result = run_as_root({"channel": channel, "heat": heat, "solid": solid}[kind], opts)
    if isinstance(result, dict):
        print(json.dumps(result))
