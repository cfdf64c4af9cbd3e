"""The Numba cache guard: index files go when any source file of the package changes, not otherwise."""
from fullsim import _cache


def _package(tmp_path):
    (tmp_path / "sub" / "__pycache__").mkdir(parents=True)
    (tmp_path / "__pycache__").mkdir()
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "sub" / "b.py").write_text("y = 2\n")
    return tmp_path


def _index_files(root):
    for p in (root / "__pycache__" / "a.f-1.py311.nbi", root / "sub" / "__pycache__" / "b.g-2.py311.nbi"):
        p.write_bytes(b"index")
    return sorted(root.rglob("*.nbi"))


def test_index_files_go_when_a_source_changes_and_stay_otherwise(tmp_path):
    root = _package(tmp_path)
    _index_files(root)
    assert _cache.clear_stale_in(root) == 2            # no stamp yet: unknown state, cleared
    assert not list(root.rglob("*.nbi"))
    kept = _index_files(root)
    assert _cache.clear_stale_in(root) == 0            # nothing changed
    assert sorted(root.rglob("*.nbi")) == kept
    (root / "sub" / "b.py").write_text("y = 3\n")      # a callee's file changes
    assert _cache.clear_stale_in(root) == 2
    assert not list(root.rglob("*.nbi"))
    (root / "c.py").write_text("")                     # a new file changes the hash too
    _index_files(root)
    assert _cache.clear_stale_in(root) == 2


def test_the_hash_reads_paths_and_contents(tmp_path):
    root = _package(tmp_path)
    h = _cache.source_hash(root)
    (root / "a.py").rename(root / "a2.py")
    assert _cache.source_hash(root) != h
