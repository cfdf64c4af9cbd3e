"""The lbmpy harness's pieces that run without lbmpy: the SIMD target and failure messages."""
import pytest

from fullsim.tools import bench


def test_simd_target_is_one_pystencils_knows_and_follows_the_cpu(monkeypatch):
    import llvmlite.binding as ll

    assert bench.simd_target() in ("avx512", "avx", "scalar")
    for feats, want in (({"avx512f": True, "avx2": True}, "avx512"), ({"avx512f": False, "avx2": True}, "avx"),
                        ({}, "scalar")):
        monkeypatch.setattr(ll, "get_host_cpu_features", lambda f=feats: f)
        assert bench.simd_target() == want


def test_a_failed_subprocess_says_what_failed_not_its_caret_line():
    with pytest.raises(RuntimeError) as e:
        bench._subprocess_json("import sys; sys.stderr.write('x.c:3: error: unknown type\\n      ^~~~\\n'); "
                               "sys.exit(1)", ["[4, 4, 4]", "double"], 1)
    msg = str(e.value)
    assert "error: unknown type" in msg and "exit 1" in msg and "[4, 4, 4] double" in msg
