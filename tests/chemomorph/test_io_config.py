"""The shared --set parser, JSON encoder and atomic writers."""
import json
import math
from dataclasses import dataclass

import numpy as np
import pytest

from chemomorph import io
from chemomorph.config import dumps, jsonable, parse_assignment


@pytest.mark.parametrize("text, key, value", [
    ("Ra=1e-3", "Ra", 1e-3), ("n = 7", "n", 7), ("method=ida", "method", "ida"),
    ("patches=[[0.3,0.7]]", "patches", [[0.3, 0.7]]), ("flow=true", "flow", True),
    ('name="a=b"', "name", "a=b"), ("x=nan", "x", math.nan),
])
def test_parse_assignment_reads_toml_literals(text, key, value):
    k, v = parse_assignment(text)
    assert k == key
    assert (math.isnan(v) and math.isnan(value)) if isinstance(value, float) and math.isnan(value) else v == value


@pytest.mark.parametrize("text", ["Ra", "=3"])
def test_parse_assignment_refuses_text_without_key(text):
    with pytest.raises(ValueError, match="KEY"):
        parse_assignment(text)


def test_jsonable_converts_numpy_dataclasses_and_non_finite():
    @dataclass
    class P:
        a: float
        b: tuple

    o = {"x": np.float32(1.5), "y": np.arange(3), "p": P(2.0, (1, 2)), 3: float("inf"), "z": np.int64(4)}
    assert jsonable(o) == {"x": 1.5, "y": [0, 1, 2], "p": {"a": 2.0, "b": [1, 2]}, "3": None, "z": 4}
    assert json.loads(dumps(o))["y"] == [0, 1, 2]


def test_savez_atomic_keeps_the_old_file_when_writing_fails(tmp_path, monkeypatch):
    p = tmp_path / "c.npz"
    io.savez_atomic(p, a=np.arange(4))

    def broken(fh, **arrays):
        fh.write(b"half a file")
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez", broken)
    with pytest.raises(OSError, match="disk full"):
        io.savez_atomic(p, a=np.zeros(4))
    with np.load(p) as z:                       # the previous checkpoint is intact
        assert np.array_equal(z["a"], np.arange(4))
    assert [f.name for f in tmp_path.iterdir()] == ["c.npz"]   # and no temporary file is left


def test_write_text_atomic_replaces_whole_file(tmp_path):
    p = io.write_text_atomic(tmp_path / "m.json", "one")
    io.write_text_atomic(p, "two")
    assert p.read_text() == "two"
