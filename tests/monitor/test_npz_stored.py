"""The .npz reader's direct read of uncompressed members (stlc.monitor.readers.npzfile) gives
what np.load gives, checks the CRC as zipfile does, and leaves the rest to np.load; the uniform
sampling checks done piece by piece (stlc.monitor.trace._steps) say what np.diff said."""

from __future__ import annotations

import numpy as np
import pytest

from stlc.errors import TraceError
from stlc.monitor import trace as tr
from stlc.monitor.readers import npzfile
from stlc.monitor.trace import read_trace

T = np.arange(50) * 0.02

CASES = {
    "float64": {"t": T, "df": np.sin(T)},
    "big-endian and float32": {"t": T.astype(">f8"), "df": np.sin(T).astype(">f4")},
    "ints and bools": {"t": T, "n": np.arange(50, dtype=np.int16), "on": np.arange(50) % 3 == 0},
    "a scalar step": {"ts": np.float64(0.02), "t0": np.float64(1.5), "df": np.cos(T)},
    "no samples": {"t": np.zeros(0), "df": np.zeros(0)},
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_the_direct_read_is_what_np_load_reads(tmp_path, name):
    path = tmp_path / "a.npz"
    np.savez(path, **CASES[name])
    got = npzfile._stored_arrays(path)
    assert got is not None  # numpy.savez stores: the direct read applies
    with np.load(path) as npz:
        want = {k: np.asarray(npz[k]) for k in npz.files}
    assert list(got) == list(want)
    for k in want:
        assert got[k].dtype == want[k].dtype and got[k].shape == want[k].shape
        assert np.array_equal(got[k], want[k])


def test_compressed_and_2d_members_go_to_np_load(tmp_path):
    np.savez_compressed(tmp_path / "c.npz", t=T, df=T)
    assert npzfile._stored_arrays(tmp_path / "c.npz") is None
    assert read_trace(tmp_path / "c.npz").samples == 50
    np.savez(tmp_path / "m.npz", t=T, df=np.zeros((50, 2)))
    assert npzfile._stored_arrays(tmp_path / "m.npz") is None
    with pytest.raises(TraceError, match=r"array 'df' has shape \(50, 2\); expected one dimension"):
        read_trace(tmp_path / "m.npz")


def test_a_damaged_member_fails_its_crc(tmp_path):
    path = tmp_path / "a.npz"
    np.savez(path, t=T, df=np.sin(T))
    data = bytearray(path.read_bytes())
    at = data.index(np.sin(T)[20:21].tobytes())  # a sample of df, inside the archive
    data[at] ^= 0x01
    path.write_bytes(bytes(data))
    with pytest.raises(TraceError, match=r"not a readable \.npz file \(Bad CRC-32 for file 'df\.npy'\)"):
        read_trace(path)


@pytest.mark.parametrize("n", [2, 3, tr._BLOCK, tr._BLOCK + 1, tr._BLOCK + 2, 3 * tr._BLOCK + 7])
def test_the_step_checks_piece_by_piece_are_np_diffs(n):
    rng = np.random.default_rng(n)
    t = 4.0 + np.arange(n) * 0.02 + rng.normal(0, 1e-7, n)
    dt = np.diff(t)
    assert tr._steps(t) == (float(dt.min()), float(dt.max()), None)
    for at in sorted({0, n // 2, n - 2, tr._BLOCK - 1, tr._BLOCK} & set(range(n - 1))):
        back = t.copy()
        back[at + 1] = back[at]  # the first step that does not increase, at each piece's edges
        assert tr._steps(back)[2] == at


def test_a_time_that_goes_back_at_a_piece_edge_names_its_sample(tmp_path):
    n = tr._BLOCK + 10
    t = np.arange(n) * 0.02
    t[tr._BLOCK + 1] = t[tr._BLOCK]
    np.savez(tmp_path / "b.npz", t=t, df=np.zeros(n))
    with pytest.raises(TraceError, match=f"time {t[tr._BLOCK + 1]:g} does not increase"):
        read_trace(tmp_path / "b.npz")


def test_the_step_does_not_depend_on_the_piece_size(monkeypatch):
    """step_of's fit check in pieces of 7 samples and in one piece gives the same step."""
    rng = np.random.default_rng(7)
    cases = []
    for n in (2, 9, 1000):
        for ts in (0.02, 1 / 60, 0.0166666668, 0.001):
            for noise in (0.0, 1e-9, 1e-6):
                cases.append(np.sort(12.5 + np.arange(n) * ts + rng.normal(0, noise, n) * (noise > 0)))
    whole = [tr.step_of(t) for t in cases]
    monkeypatch.setattr(tr, "_BLOCK", 7)
    assert [tr.step_of(t) for t in cases] == whole
    assert tr.step_of(np.arange(1000) * 0.02) == 0.02
