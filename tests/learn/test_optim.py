"""Adam and clipping on flat vectors: bit-equal to torch.optim.Adam and clip_grad_norm_."""

import pytest
import torch

from swarmscale.config import ModelConfig
from swarmscale.learn.inductor import ShapeCompiled
from swarmscale.learn.optim import (
    FlatAdam,
    adam_update,
    clip_coefficient,
    flatten_parameters,
    parameter_layout,
    unflatten,
)
from swarmscale.policy.model import GraphQNetwork
from swarmscale.toolchain import check_compiler


def test_flat_adam_and_adam_update_equal_torch_adam_bitwise():
    torch.manual_seed(0)
    a = torch.nn.Parameter(torch.randn(50))
    b = torch.nn.Parameter(a.detach().clone())
    c = a.detach().clone()
    m, v = torch.zeros(50), torch.zeros(50)
    ours = FlatAdam(a, lr=1e-3)
    ref = torch.optim.Adam([b], lr=1e-3, foreach=False)
    for t in range(1, 21):
        g = torch.randn(50)
        a.grad, b.grad = g.clone(), g.clone()
        ours.step()
        ref.step()
        step_size = torch.tensor(1e-3 / (1 - 0.9 ** t))
        bc2 = torch.tensor((1 - 0.999 ** t) ** 0.5)
        c, m, v = adam_update(c, m, v, g, step_size, bc2, (0.9, 0.999), 1e-8)
    assert torch.equal(a, b) and torch.equal(c, b)


def test_clip_coefficient_equals_clip_grad_norm():
    torch.manual_seed(1)
    params = [torch.nn.Parameter(torch.randn(s)) for s in ((3, 4), (7,), (2, 2, 2))]
    for p in params:
        p.grad = torch.randn_like(p) * 3
    grads = [p.grad.clone() for p in params]
    torch.nn.utils.clip_grad_norm_(params, 0.5)
    coef = clip_coefficient(grads, 0.5)
    assert 0 < coef < 1
    for p, g in zip(params, grads, strict=True):
        assert torch.equal(p.grad, g * coef)
    assert clip_coefficient([torch.full((3,), 1e-3)], 10.0) == 1.0  # never scales up


def test_layout_views_and_unflatten_round_trip():
    model = GraphQNetwork(ModelConfig(hidden=8, head_hidden=8))
    layout = parameter_layout(model)
    flat = flatten_parameters(model)
    assert layout.size == flat.numel() == sum(p.numel() for p in model.parameters())
    views = layout.views(flat)
    for (name, p), (vname, v) in zip(model.named_parameters(), views.items(), strict=True):
        assert name == vname and torch.equal(p, v)
    other = GraphQNetwork(ModelConfig(hidden=8, head_hidden=8))
    unflatten(other, flat * 2)
    assert torch.equal(flatten_parameters(other), flat * 2)
    with pytest.raises(ValueError, match="flat vector of"):
        unflatten(other, flat[:-1])


def test_missing_compiler_is_named(monkeypatch):
    monkeypatch.setenv("PATH", "/nonexistent")
    monkeypatch.delenv("CXX", raising=False)
    with pytest.raises(RuntimeError, match="train.compile: true needs a C\\+\\+ compiler"):
        check_compiler()
    with pytest.raises(RuntimeError, match="train.compile: false"):
        ShapeCompiled(lambda x: x, "identity")


def test_inductor_module_does_not_import_torch_at_import_time():
    """Importing the compile module and checking the compiler must not load torch."""
    import subprocess
    import sys

    code = ("import sys; import swarmscale.learn.inductor; import swarmscale.toolchain as m; "
            "m.check_compiler(); print('torch' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
