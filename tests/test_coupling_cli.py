"""``hybrid demo``: bad input is one line and exit 2; a tiny run writes the documented HDF5 and PNG."""

import json

import h5py
import numpy as np
import pytest

from hybrid.cli import main
from hybrid.commands.demo import boundary_force


def test_edge_force_cache_is_read_back(cache):
    """The ``cache`` fixture (tests/conftest.py) fitted once; a second look-up reads the file."""
    assert len(list(cache.glob("*.json"))) == 1
    a, b = boundary_force(1.0, 1.0, cache, quick=True), boundary_force(1.0, 1.0, cache, quick=True)
    np.testing.assert_array_equal(a.F, b.F)


@pytest.mark.parametrize("args, name", [
    (["coupled-heat", "--dr", "-1"], "dr"),
    (["coupled-heat", "--hot", "10"], "kT_hot"),
    (["coupled-heat", "--buffer", "0.2"], "buffer"),
    (["coupled-heat", "--nx", "2"], "nx"),
    (["coupled-heat", "--kernel", "gauss"], "kernel"),
    (["coupled-couette", "--u-top", "0"], "u_top"),
    (["coupled-couette", "--runs", "0"], "runs"),
    (["coupled-couette", "--interval", "33"], "interval"),
    (["coupled-couette", "--background-pressure", "high"], "background_pressure"),
    (["coupled-heat", "--background-pressure", "-1"], "background_pressure"),
])
def test_bad_input_is_one_line_and_exit_2(args, name, capsys, cache, tmp_path):
    code = main(["demo", *args, "--cache", str(cache), "--out", str(tmp_path / "x.h5")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and err[0].startswith(f"hybrid: error: {name}: must be"), err
    assert not (tmp_path / "x.h5").exists()


def test_unknown_demo_is_an_argparse_error(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["demo", "coupled-nothing"])
    assert exc.value.code == 2


def test_missing_transport_file_is_one_line(capsys, cache, tmp_path):
    code = main(["demo", "coupled-heat", "--transport", str(tmp_path / "none.h5"), "--cache", str(cache)])
    assert code == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


@pytest.mark.parametrize("demo", ["coupled-heat", "coupled-couette"])
def test_tiny_demo_writes_file_and_plot(demo, cache, tmp_path, capsys):
    out = tmp_path / f"{demo}.h5"
    # the Couette demo's default range, dr = 3 (the heat demo's 2.5), needs a ghost band 6 rows deep: the MD zone
    # >= 6 + dr + 3 = 12 high and 9 SPH rows (>= buffer + 2 dr = 8.5)
    couette = demo == "coupled-couette"
    extra = ["--runs", "1", "--startup-time", "2"] if couette else []
    code = main(["demo", demo, "--quick", "--blocks", "4", "--block-time", "1", "--nx", "8",
                 "--md-height", "12" if couette else "11", "--sph-rows", "9" if couette else "8", "--buffer", "2.5",
                 *extra, "--cache", str(cache), "--out", str(out)])
    assert code == 0
    text = capsys.readouterr().out
    assert "ledger balance" in text and f"wrote {out}" in text
    assert out.with_suffix(".png").stat().st_size > 10_000
    with h5py.File(out, "r") as f:
        assert f.attrs["layout"] == "hybrid-coupled/1"
        for key in ("git_revision", "numba", "command_line", "summary"):
            assert key in f.attrs
        assert max(json.loads(f.attrs["balance"]).values()) < 1e-10
        channel = json.loads(f.attrs["demo"])["channel"]
        assert channel["nx"] == 8 and channel["dr"] == (3.0 if couette else 2.5)
        for group in ("values", "md", "sph", "ledger", "boundary_force", "flux_blocks", "geometry"):
            assert group in f
        assert f["ledger/t"].shape == f["ledger/md_E"].shape
        if demo == "coupled-couette":
            assert f["startup/runs"].shape[0] == 1
