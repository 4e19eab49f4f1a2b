"""ShapeCompiled: one compile per signature; inductor's outer-loop-fusion bug is retried cleanly."""

import pytest
import torch

from swarmscale.learn import inductor
from swarmscale.learn.inductor import ShapeCompiled


def _fn(x, y):
    return torch.softmax(x.masked_fill(y < 0, float("-inf")), dim=-1) * 2.0


def _inputs(rows, cols):
    y = torch.rand(rows, cols)
    y[:, 0] = -1.0  # one masked slot per row, never a whole row
    return torch.randn(rows, cols), y


@pytest.mark.slow  # inductor compiles: seconds each on a cold cache
def test_compiles_once_per_signature_and_matches_eager():
    f = ShapeCompiled(_fn, "softmax")
    x, y = _inputs(3, 4)
    torch.testing.assert_close(f(x, y), _fn(x, y))
    f(*_inputs(3, 4))
    assert len(f.cache) == 1
    f(*_inputs(2, 4))
    assert len(f.cache) == 2


@pytest.mark.slow  # inductor compiles: seconds each on a cold cache
def test_graphs_get_a_cpp_wrapper_with_the_python_wrappers_values_bitwise(monkeypatch):
    import torch._inductor as ti
    import torch._inductor.config as inductor_config

    real, wrapper = ti.compile, []

    def spy(graph, inputs):
        wrapper.append(inductor_config.cpp_wrapper)
        return real(graph, inputs)

    monkeypatch.setattr(ti, "compile", spy)
    ambient = inductor_config.cpp_wrapper
    x, y = _inputs(6, 5)
    with_cpp = ShapeCompiled(_fn, "softmax")(x, y)
    monkeypatch.setattr(inductor, "CPP_WRAPPER", False)
    with_python = ShapeCompiled(_fn, "softmax")(x, y)
    assert wrapper == [True, False]  # the default is C++; the setting reaches inductor
    assert inductor_config.cpp_wrapper is ambient  # patched for the compilation only
    assert torch.equal(with_cpp, with_python)  # the same kernels: the same bits
    torch.testing.assert_close(with_cpp, _fn(x, y))


def test_warns_once_when_signatures_keep_coming(caplog, monkeypatch):
    import torch._inductor as ti

    # the count of signatures is what is checked, not inductor: each traced graph runs as
    # it is (a C++ compilation per signature would cost seconds each on a cold cache)
    monkeypatch.setattr(ti, "compile", lambda graph, inputs: graph)
    f = ShapeCompiled(_fn, "softmax", warn_after=2)
    with caplog.at_level("WARNING", logger="swarmscale.learn.inductor"):
        for rows in (2, 3):
            f(*_inputs(rows, 4))
        assert not caplog.records  # two signatures: within the limit
        f(*_inputs(4, 4))
        f(*_inputs(5, 4))
    warnings = [r.getMessage() for r in caplog.records if r.levelname == "WARNING"]
    assert len(warnings) == 1 and warnings[0].startswith("softmax: 3 input signatures")
    assert "[(4, 4), (4, 4)]" in warnings[0]  # names the shapes of the signature that tipped it


@pytest.mark.slow  # inductor compiles: seconds each on a cold cache
def test_codegen_key_error_is_retried_with_a_fresh_trace_without_outer_loop_fusion(monkeypatch):
    import torch._inductor as ti
    from torch._inductor.codegen.cpp import CppScheduling

    real, calls, fusion = ti.compile, [], []
    original = CppScheduling.can_fuse_vertical_outer_loop

    def flaky(graph, inputs):
        calls.append(graph)
        fusion.append(CppScheduling.can_fuse_vertical_outer_loop is original)
        if len(calls) == 1:
            raise RuntimeError("InductorError: KeyError: 'buf82'")
        return real(graph, inputs)

    monkeypatch.setattr(ti, "compile", flaky)
    f = ShapeCompiled(_fn, "softmax")
    x, y = _inputs(5, 3)
    torch.testing.assert_close(f(x, y), _fn(x, y))
    assert len(calls) == 2 and calls[0] is not calls[1]  # traced again, not the spent graph
    assert fusion == [True, False]  # the retry ran without outer-loop fusion ...
    assert CppScheduling.can_fuse_vertical_outer_loop is original  # ... and restored it


def test_other_compile_errors_are_not_swallowed(monkeypatch):
    import torch._inductor as ti

    monkeypatch.setattr(ti, "compile", lambda g, i: (_ for _ in ()).throw(RuntimeError("boom")))
    with pytest.raises(RuntimeError, match="boom"):
        ShapeCompiled(_fn, "softmax")(torch.randn(2, 2), torch.randn(2, 2))
    assert inductor is not None
