"""Adam and gradient clipping as plain tensor functions, on flat parameter vectors.

DGQL's learner (:mod:`swarmscale.learn.step`) keeps each seed's parameters as one
flat vector (a row of an ``(S, P)`` tensor), so Adam and clipping are a
handful of elementwise ops on one tensor, and they can live inside the traced,
``vmap``-ed gradient step:

* :func:`adam_update` is ``torch.optim.Adam``'s single-tensor update
  (``foreach=False``, no weight decay, no amsgrad), kernel for kernel, out of
  place; :class:`FlatAdam` is the same update in place with its state, for
  one parameter (both bit-equal to ``torch.optim.Adam``, ``tests/learn/test_optim.py``).
* :func:`clip_coefficient` is ``torch.nn.utils.clip_grad_norm_``'s factor,
  the norm taken over the per-parameter norms as that function does.
* :func:`parameter_layout` and :func:`unflatten` map between a network's
  parameters and its flat vector (``model.parameters()`` order).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import torch
from torch import Tensor, nn

__all__ = [
    "FlatAdam", "ParameterLayout", "adam_update", "clip_coefficient", "flatten_parameters",
    "parameter_layout", "unflatten",
]


@dataclass(frozen=True)
class ParameterLayout:
    """Where each parameter of a network lives in its flat vector."""

    names: tuple[str, ...]
    """Parameter names, ``named_parameters()`` order."""
    shapes: tuple[tuple[int, ...], ...]
    """Shape of each parameter."""
    numels: tuple[int, ...]
    """Element count of each parameter (its length in the flat vector)."""

    @property
    def size(self) -> int:
        """Length P of the flat vector."""
        return sum(self.numels)

    def views(self, flat: Tensor) -> dict[str, Tensor]:
        """Name -> view of ``flat`` shaped like the parameter (for ``functional_call``).

        Shapes:
            flat: (P,) -> views of it
        """
        parts = flat.split(self.numels)
        return {n: t.view(s) for n, t, s in zip(self.names, parts, self.shapes, strict=True)}


def parameter_layout(model: nn.Module) -> ParameterLayout:
    """The flat layout of ``model``'s parameters."""
    named = list(model.named_parameters())
    return ParameterLayout(
        tuple(n for n, _ in named), tuple(tuple(p.shape) for _, p in named),
        tuple(p.numel() for _, p in named),
    )


def flatten_parameters(model: nn.Module) -> Tensor:
    """A copy of ``model``'s parameters as one flat vector (``parameters()`` order).

    Shapes:
        output: (P,)
    """
    return torch.cat([p.detach().reshape(-1) for p in model.parameters()])


@torch.no_grad()
def unflatten(model: nn.Module, flat: Tensor) -> nn.Module:
    """Copy a flat vector into ``model``'s parameters (in place); returns ``model``.

    Raises:
        ValueError: ``flat`` does not hold exactly the model's parameters.
    """
    layout = parameter_layout(model)
    if flat.shape != (layout.size,):
        raise ValueError(f"unflatten: need a flat vector of {layout.size}, got {tuple(flat.shape)}")
    for p, v in zip(model.parameters(), layout.views(flat).values(), strict=True):
        p.copy_(v)
    return model


def adam_update(
    param: Tensor, exp_avg: Tensor, exp_avg_sq: Tensor, grad: Tensor, step_size: Tensor,
    bc2_sqrt: Tensor, betas: tuple[float, float], eps: float,
) -> tuple[Tensor, Tensor, Tensor]:
    """``torch.optim.Adam``'s single-tensor update, out of place: (param, exp_avg, exp_avg_sq).

    The same ATen kernels in the same order as ``torch.optim.Adam(foreach=False)``
    (``lerp``, ``mul`` + ``addcmul``, ``sqrt``/``div``/``add``, and
    ``param - step_size * exp_avg / denom``, which is how ``addcdiv`` rounds),
    so an eager step is bit-identical to torch's. Out of place so that it can
    run under ``torch.func`` transforms; the caller writes the results back.
    The step count lives with the caller, which passes ``step_size = lr /
    (1 - beta1^t)`` and ``bc2_sqrt = sqrt(1 - beta2^t)`` as 0-d tensors (inside
    a compiled graph a new step count then never triggers a recompilation).

    Shapes:
        param, exp_avg, exp_avg_sq, grad: (P,) alike; step_size, bc2_sqrt: ()
    """
    beta1, beta2 = betas
    exp_avg = exp_avg.lerp(grad, 1 - beta1)
    exp_avg_sq = (exp_avg_sq * beta2).addcmul(grad, grad, value=1 - beta2)
    denom = (exp_avg_sq.sqrt() / bc2_sqrt).add(eps)
    return param - step_size * exp_avg / denom, exp_avg, exp_avg_sq


class FlatAdam:
    """Adam on one parameter tensor, the exact update of ``torch.optim.Adam``.

    Args:
        param: The parameter (its ``.grad`` is read by :meth:`step`).
        lr: Learning rate.
        betas: (beta1, beta2).
        eps: Denominator epsilon.
    """

    def __init__(self, param: Tensor, lr: float, betas: tuple[float, float] = (0.9, 0.999),
                 eps: float = 1e-8):
        self.param, self.lr, self.betas, self.eps = param, lr, betas, eps
        self.exp_avg = torch.zeros_like(param)
        self.exp_avg_sq = torch.zeros_like(param)
        self.steps = 0

    def scalars(self) -> tuple[float, float]:
        """Advance the step count; return (step size, sqrt of the 2nd-moment bias correction)."""
        beta1, beta2 = self.betas
        self.steps += 1
        bias_correction1 = 1 - beta1 ** self.steps
        bias_correction2 = 1 - beta2 ** self.steps
        return self.lr / bias_correction1, bias_correction2 ** 0.5

    @torch.no_grad()
    def step(self) -> None:
        """One Adam update from ``param.grad``."""
        beta1, beta2 = self.betas
        grad = self.param.grad
        step_size, bc2_sqrt = self.scalars()
        self.exp_avg.lerp_(grad, 1 - beta1)
        self.exp_avg_sq.mul_(beta2).addcmul_(grad, grad, value=1 - beta2)
        denom = (self.exp_avg_sq.sqrt() / bc2_sqrt).add_(self.eps)
        self.param.addcdiv_(self.exp_avg, denom, value=-step_size)


def clip_coefficient(grads: Sequence[Tensor], max_norm: float) -> Tensor:
    """``clip_grad_norm_``'s factor ``min(1, max_norm / (|g| + 1e-6))`` over several tensors.

    ``|g|`` is the 2-norm of the per-tensor 2-norms, as ``clip_grad_norm_``
    computes it for a list of parameters.

    Shapes:
        grads: tensors of any shapes -> ()
    """
    norms = torch.stack([torch.linalg.vector_norm(g) for g in grads])
    total = torch.linalg.vector_norm(norms)
    return torch.clamp(max_norm / (total + 1e-6), max=1.0)
