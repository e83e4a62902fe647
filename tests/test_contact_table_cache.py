"""The contact table is computed once and kept on disk: later processes read the same bits, a
damaged or foreign file is computed afresh, and a cache that cannot be written is only slower."""

from __future__ import annotations

import numpy as np
import pytest

from vtsafety.contact import ContactParams, build_contact_model
from vtsafety.contact.model import GEOMETRY_TABLE, _table_key, _table_path

# a coarse grid: the cache logic does not depend on the table's size, and this one fills in a blink
GRID = {"table_shift": (-0.01, 0.01, 1.0e-3), "table_roll": (-0.01, 0.01, 5.0e-3)}


def _build(**params):
    return build_contact_model(params=ContactParams(geometry_mode=GEOMETRY_TABLE, **params), **GRID)


def _stored(directory):
    return sorted((directory / "contact-tables").glob("*.npy"))


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    return tmp_path


def test_a_stored_table_is_read_back_bit_for_bit(cache, monkeypatch):
    fresh = _build()
    files = _stored(cache)
    assert len(files) == 1 and files[0].with_suffix(".sha256").is_file()
    # read back: the fill is never called again, and the model holds the same bits
    from vtsafety.contact import kernel

    monkeypatch.setattr(kernel, "fill_table", lambda *a: pytest.fail("the stored table was not used"))
    again = _build()
    assert again.table.tobytes() == fresh.table.tobytes()
    for name, a, b in zip(fresh._fields, again, fresh):  # and the rest of the model alike
        assert (np.array_equal(a, b, equal_nan=True) if isinstance(a, np.ndarray) else a == b), name


def test_a_damaged_stored_table_is_computed_afresh_and_replaced(cache):
    fresh = _build()
    (path,) = _stored(cache)
    raw = bytearray(path.read_bytes())
    raw[-100] ^= 0x10  # one bit of one table value
    path.write_bytes(bytes(raw))
    again = _build()
    assert again.table.tobytes() == fresh.table.tobytes()
    # the file holds the right table again
    assert _stored(cache) == [path]
    assert np.load(path).tobytes() == fresh.table.tobytes()
    # and a truncated one as well
    path.write_bytes(path.read_bytes()[:1000])
    assert _build().table.tobytes() == fresh.table.tobytes()


def test_every_setting_of_the_pair_gives_its_own_table(cache):
    a = _build()
    b = _build(track_gauge=1.437)
    assert len(_stored(cache)) == 2 and a.table.tobytes() != b.table.tobytes()
    shifts = np.arange(-0.01, 0.01 + 0.5e-3, 1e-3)
    rolls = np.arange(-0.01, 0.01 + 2.5e-3, 5e-3)
    assert _table_key(a, shifts, rolls) != _table_key(a, shifts, rolls[:-1])
    assert _table_path("x").parent.parent == cache


def test_a_cache_that_cannot_be_written_is_only_slower(cache):
    # the tables' folder cannot be made (a file of its name; a read-only or full disk fails alike,
    # and root may write into read-only folders, so this is the case every user can test)
    (cache / "contact-tables").write_text("not a folder")
    model = _build()
    assert model.table.shape[2] == 21 and (cache / "contact-tables").read_text() == "not a folder"
    assert model.table.tobytes() == _build().table.tobytes()
