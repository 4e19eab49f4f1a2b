"""The optimiser side of DGQL's learning step: one flat parameter, Adam, the fused update.

* :func:`flatten_parameters` makes every parameter of a network a view into
  one flat tensor, so Adam and clipping run on one tensor.
* :class:`FlatAdam` is ``torch.optim.Adam``'s exact single-tensor update on it
  (bit-equal, tested).
* :class:`FusedGATUpdate` is a whole gradient step of a GAT graph Q-network --
  TD loss, hand-derived gradients (:class:`swarmscale.dense.GATTDStep`),
  optional gradient-norm clipping and the Adam update -- written as one
  function of tensors, so that ``torch.compile`` turns it into one graph
  (``train.compile: true``). Its target and acting forwards
  (:meth:`FusedGATUpdate.q_values`) are compiled alike.

Compiled and eager forms compute the same maths; they differ in float
rounding only (inductor fuses and reorders elementwise ops), which
``tests/test_optim.py`` bounds over a run of updates.
"""

from __future__ import annotations

import logging

import torch
from torch import Tensor, nn

from swarmscale.dense import GATTDStep

log = logging.getLogger(__name__)

__all__ = ["FlatAdam", "FusedGATUpdate", "check_compiler", "flatten_parameters"]


def flatten_parameters(model: nn.Module) -> nn.Parameter:
    """Make every parameter (and its gradient) a view into one flat tensor.

    Adam and gradient clipping then run on one tensor instead of one per
    parameter (the same elementwise maths). ``state_dict``/``load_state_dict``
    work unchanged (views, in-place copies).

    Returns:
        The flat parameter, in ``model.parameters()`` order.
    """
    params = list(model.parameters())
    flat = nn.Parameter(torch.cat([p.detach().reshape(-1) for p in params]))
    flat.grad = torch.zeros_like(flat)
    offset = 0
    for p in params:
        n = p.numel()
        p.data = flat.data[offset:offset + n].view_as(p)
        p.grad = flat.grad[offset:offset + n].view_as(p)
        offset += n
    return flat


class FlatAdam:
    """Adam on one flat parameter tensor, the exact update of ``torch.optim.Adam``.

    Same arithmetic, in the same order, as PyTorch's single-tensor Adam
    (no weight decay, no amsgrad), without the optimizer wrapper's per-call
    overhead (``tests/test_train.py`` checks bit-equality with torch's).

    Args:
        param: The flat parameter (its ``.grad`` is read).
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


def check_compiler() -> str:
    """The C++ compiler torch inductor will use; raise a clear error when there is none.

    Raises:
        RuntimeError: No C++ compiler (``$CXX``, ``c++``, ``g++``, ``clang++``) on PATH.
    """
    import os
    import shutil

    for name in (os.environ.get("CXX"), "c++", "g++", "clang++"):
        if name and shutil.which(name):
            return str(shutil.which(name))
    raise RuntimeError(
        "train.compile: true needs a C++ compiler for torch inductor, and none of $CXX, c++, "
        "g++, clang++ is on PATH; install one (e.g. apt install g++) or set train.compile: false"
    )


def _clip_coef(grad: Tensor, max_norm: float) -> Tensor:
    """``torch.nn.utils.clip_grad_norm_``'s factor for one tensor: min(1, c / (|g| + 1e-6))."""
    total = torch.linalg.vector_norm(grad)
    return torch.clamp(max_norm / (total + 1e-6), max=1.0)


class _ShapeCompiled:
    """A tensor function compiled by inductor once per input signature, without dynamo.

    ``torch.compile`` puts a dynamo frame with guards in front of every call
    (~60-150 us here, a third of the whole learning step at the paper's
    sizes). These functions are pure tensor code whose only varying inputs
    are tensors, so each new signature (shapes, dtypes, which inputs are
    None) is traced once with ``make_fx`` into an FX graph (on fake tensors,
    so tracing computes and mutates nothing) and handed to
    ``torch._inductor.compile``; calls
    then go straight to the compiled graph. In-place updates of inputs (Adam)
    are applied by the compiled graph as in eager.

    Args:
        fn: ``fn(*tensors_or_None) -> tensor(s)``; no Python scalars.
        name: For the log line of each compilation.
    """

    def __init__(self, fn, name: str):
        self.fn, self.name = fn, name
        self.cache: dict[tuple, object] = {}

    @staticmethod
    def _signature(args: tuple) -> tuple:
        return tuple(None if a is None else (tuple(a.shape), a.dtype) for a in args)

    def __call__(self, *args):
        key = self._signature(args)
        compiled = self.cache.get(key)
        if compiled is None:
            compiled = self._compile(key, args)
        return compiled(*[a for a in args if a is not None])

    def _compile(self, key: tuple, args: tuple):
        import time

        from torch._inductor import compile as inductor_compile
        from torch.fx.experimental.proxy_tensor import make_fx

        start = time.perf_counter()
        present = [i for i, a in enumerate(args) if a is not None]

        def bound(*tensors):
            full = [None] * len(args)
            for i, t in zip(present, tensors, strict=True):
                full[i] = t
            return self.fn(*full)

        from torch._subclasses.fake_tensor import FakeTensorMode
        from torch.fx.experimental.symbolic_shapes import ShapeEnv

        # fake inputs with a (static) shape env: as dynamo hands them to inductor, which
        # then uses its on-disk FX graph cache (a later job skips the C++ compile)
        fake_mode = FakeTensorMode(shape_env=ShapeEnv())
        fakes = [fake_mode.from_tensor(args[i], static_shapes=True) for i in present]
        import torch._inductor.config as inductor_config

        with torch.no_grad(), inductor_config.patch(compile_threads=1):  # a job owns 1 core
            with fake_mode:
                graph = make_fx(bound)(*fakes)
            compiled = inductor_compile(graph, fakes)
        self.cache[key] = compiled
        log.info("compiled %s for %s in %.1f s", self.name,
                 [k[0] for k in key if k is not None], time.perf_counter() - start)
        return compiled


class FusedGATUpdate:
    """One whole DGQL gradient step of a GAT graph Q-network, as one tensor function.

    ``loss = update(obs, nbr, actions, y, uniforms)`` builds the layer's
    gather/scatter indices from the neighbour indices, turns the dropout
    uniforms into masks, computes the TD loss and its gradients by hand
    (:class:`~swarmscale.dense.GATTDStep`), clips them (when ``grad_clip`` is
    set, as ``clip_grad_norm_``) and applies Adam to the flat parameter in
    place. The weights are read from the flat vector inside the function, not
    from the modules, so a compiled graph sees every alias of what it writes.
    Eager, it is bit-identical to ``GATTDStep`` + ``clip_grad_norm_`` +
    :class:`FlatAdam` (tested).

    Args:
        model: The online network (aggregator ``gat``, parameters flattened by
            :func:`flatten_parameters` into ``flat``).
        flat: The flat parameter.
        adam: The optimiser state of ``flat``.
        grad_clip: Gradient-norm clip, or None.
        compile: Compile the update and the forward with inductor
            (:class:`_ShapeCompiled`: one graph per input shape).
    """

    def __init__(self, model: nn.Module, flat: nn.Parameter, adam: FlatAdam,
                 grad_clip: float | None = None, compile: bool = False):
        self.step_fn = GATTDStep(model)
        self.model = model
        self.flat, self.adam, self.grad_clip = flat, adam, grad_clip
        self.shapes = [tuple(p.shape) for p in self.step_fn.params]
        self.numels = [p.numel() for p in self.step_fn.params]
        if sum(self.numels) != flat.numel():
            raise ValueError("FusedGATUpdate: flat does not hold exactly the model's parameters")
        self.p_drop = float(model.dropout.p)
        self._update = self._update_eager
        self._q = self._q_eager
        if compile:
            check_compiler()
            self._update = _ShapeCompiled(self._update_eager, "gradient step")
            self._q = _ShapeCompiled(self._q_eager, "Q forward")

    def block_uniforms(self, count: int, b: int, n: int) -> list[Tensor] | None:
        """Dropout uniforms of ``count`` steps, one draw per layer (global RNG).

        Step ``c`` of layer ``l`` keeps unit ``u`` where ``uniforms[l][c, u] >= p``
        (the update turns them into inverted-dropout masks).

        Returns:
            One (count, B * N, hidden) tensor per layer, or None when dropout
            is inactive.
        """
        if not self.model.training or self.p_drop == 0:
            return None
        return [torch.rand(count, b * n, conv.out_channels) for conv in self.step_fn.convs]

    def _views(self, flat: Tensor) -> list[Tensor]:
        return [t.view(s) for t, s in zip(flat.split(self.numels), self.shapes, strict=True)]

    def _index(self, nbr: Tensor) -> tuple[Tensor, Tensor]:
        return self.step_fn.indices(nbr.long().unsqueeze(0))[0]

    def _update_eager(
        self, flat: Tensor, exp_avg: Tensor, exp_avg_sq: Tensor, step_size: Tensor,
        bc2_sqrt: Tensor, obs: Tensor, nbr: Tensor, actions: Tensor, target: Tensor,
        *uniforms: Tensor,
    ) -> Tensor:
        beta1, beta2 = self.adam.betas
        masks = None
        if uniforms and uniforms[0] is not None:
            keep = 1 - self.p_drop
            masks = [(u >= self.p_drop).to(obs.dtype).div_(keep) for u in uniforms]
        loss, grads = self.step_fn._grads(self._views(flat), obs, self._index(nbr),
                                          actions.long(), target, masks)
        grad = torch.cat([g.reshape(-1) for g in grads])
        if self.grad_clip is not None:
            grad = grad * _clip_coef(grad, self.grad_clip)
        exp_avg.lerp_(grad, 1 - beta1)
        exp_avg_sq.mul_(beta2).addcmul_(grad, grad, value=1 - beta2)
        denom = (exp_avg_sq.sqrt() / bc2_sqrt).add_(self.adam.eps)
        flat.sub_(step_size * exp_avg / denom)
        return loss

    @torch.no_grad()
    def __call__(
        self, obs: Tensor, nbr: Tensor, actions: Tensor, target: Tensor,
        uniforms: list[Tensor] | None = None,
    ) -> Tensor:
        """One gradient step; returns the (pre-update) TD loss.

        Args:
            obs: Observations of the batch.
            nbr: Neighbour indices within each swarm (any integer dtype).
            actions: Taken actions.
            target: TD targets y.
            uniforms: This step's dropout uniforms, one (B * N, hidden) per
                layer (a slice of :meth:`block_uniforms`); drawn here when
                None and dropout is active.

        Shapes:
            obs: (B, N, n_obs); nbr: (B, N, kk); actions, target: (B, N) -> ()
        """
        b, n, _ = obs.shape
        if uniforms is None:
            drawn = self.block_uniforms(1, b, n)
            uniforms = None if drawn is None else [u[0] for u in drawn]
        step_size, bc2_sqrt = self.adam.scalars()
        return self._update(
            self.flat.data, self.adam.exp_avg, self.adam.exp_avg_sq,
            torch.tensor(step_size), torch.tensor(bc2_sqrt), obs, nbr, actions, target,
            *(uniforms if uniforms is not None else (None,)),
        )

    def _q_eager(self, flat: Tensor, obs: Tensor, nbr: Tensor) -> Tensor:
        return self.step_fn.q_values(self._views(flat), obs, self._index(nbr))

    @torch.no_grad()
    def q_values(self, flat: Tensor, obs: Tensor, nbr: Tensor) -> Tensor:
        """Q-values (no dropout) of the network whose flat parameters are ``flat``.

        Args:
            flat: Flat parameters of this architecture (the online, target or
                validation network), in ``parameters()`` order.
            obs: Observations.
            nbr: Neighbour indices (any integer dtype).

        Shapes:
            obs: (B, N, n_obs); nbr: (B, N, kk) -> (B, N, n_actions)
        """
        return self._q(flat, obs, nbr)
