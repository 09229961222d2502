"""Bitwise equality of nested run results, shared by the resume tests: arrays by their bytes,
floats by their IEEE bits (-0.0 and NaN payloads count), dicts, lists and the rest by ==."""

import struct

import numpy as np


def assert_bitwise(a, b, where="result"):
    if isinstance(a, dict):
        assert sorted(a) == sorted(b), where
        for k in a:
            assert_bitwise(a[k], b[k], f"{where}/{k}")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), where
        for i, (u, v) in enumerate(zip(a, b)):
            assert_bitwise(u, v, f"{where}/{i}")
    elif isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        assert a.shape == b.shape and a.dtype == b.dtype, where
        assert a.tobytes() == b.tobytes(), f"{where}: differs by up to {np.nanmax(np.abs(a - b))}"
    elif isinstance(a, (float, np.floating)):
        assert struct.pack("<d", a) == struct.pack("<d", b), f"{where}: {a!r} != {b!r}"
    else:
        assert a == b, where
