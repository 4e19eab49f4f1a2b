"""Compile pure tensor functions with torch inductor once per input signature, no dynamo.

The learner's functions (:mod:`swarmscale.learn.step`) are pure tensor code whose
only varying inputs are tensors, called tens of thousands of times on tiny
inputs. ``torch.compile`` puts a dynamo frame with guards in front of every
call, which at these sizes costs a large share of the call itself. So each
new signature (shapes, dtypes, which inputs are None) is traced once with
``make_fx`` into an aten-level FX graph (on fake tensors, so tracing computes
and mutates nothing; ``torch.func`` transforms such as ``grad_and_value`` and
``vmap`` inside the function are traced through into plain aten ops) and
handed to ``torch._inductor.compile``; calls then go straight to the compiled
graph. In-place updates of inputs are applied by the compiled graph as in
eager.

The graph's wrapper (the code that allocates buffers, reinterprets views and
calls the kernels and the aten matmuls in order) is generated in C++
(inductor's ``cpp_wrapper``), not in Python: at these sizes the Python
wrapper's per-buffer calls were about a quarter of a one-seed gradient step
(0.35 ms of 1.2 ms). The kernels are the same, so are the values, bit for bit
(docs/PERFORMANCE.md, *C++ graph wrappers*).

This uses private torch APIs (``make_fx``, ``FakeTensorMode``, ``ShapeEnv``,
``torch._inductor.compile``), which is why ``pyproject.toml`` pins torch
exactly. They are confined to this module.

This module imports torch lazily. The compiler check it runs before compiling
is :func:`swarmscale.toolchain.check_compiler`, which the workflow also calls
at DAG-parse time.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from typing import Any

from swarmscale.toolchain import check_compiler

log = logging.getLogger(__name__)

__all__ = ["CPP_WRAPPER", "ShapeCompiled"]

#: Generate each compiled graph's wrapper in C++ (inductor's ``cpp_wrapper``).
CPP_WRAPPER = True


class ShapeCompiled:
    """A tensor function compiled by inductor once per input signature, without dynamo.

    Args:
        fn: ``fn(*tensors_or_None) -> tensor(s)``; no Python scalars among the inputs.
        name: For the log line of each compilation and for error messages.
        warn_after: Log a warning once when more signatures than this have been
            compiled. Every signature costs a compilation (about 1-30 s on a cold
            cache), so a count that keeps growing means an input shape varies from
            call to call, as the scale-aware target forward once did (up to 110
            graphs; PERFORMANCE.md). The count is per function: a run of the paper
            config compiles 3 Q forwards and 1 gradient step, a scale-aware run
            23 Q forwards (acting and target per N, and validation) and 11 steps.

    Attributes:
        cache: Signature -> compiled callable (one entry per traced signature).
    """

    def __init__(self, fn: Callable[..., Any], name: str, warn_after: int = 32):
        check_compiler()
        self.fn, self.name, self.warn_after = fn, name, int(warn_after)
        self.cache: dict[tuple, Callable[..., Any]] = {}

    @staticmethod
    def _signature(args: tuple) -> tuple:
        return tuple(None if a is None else (tuple(a.shape), a.dtype) for a in args)

    def __call__(self, *args):
        """Run the compiled graph of this signature (compiling it on first sight)."""
        key = self._signature(args)
        compiled = self.cache.get(key)
        if compiled is None:
            compiled = self._compile(key, args)
        return compiled(*[a for a in args if a is not None])

    def _compile(self, key: tuple, args: tuple) -> Callable[..., Any]:
        import torch
        import torch._inductor.config as inductor_config
        from torch._inductor import compile as inductor_compile
        from torch._subclasses.fake_tensor import FakeTensorMode
        from torch.fx.experimental.proxy_tensor import make_fx
        from torch.fx.experimental.symbolic_shapes import ShapeEnv

        start = time.perf_counter()
        present = [i for i, a in enumerate(args) if a is not None]

        def bound(*tensors):
            full: list[Any] = [None] * len(args)
            for i, t in zip(present, tensors, strict=True):
                full[i] = t
            return self.fn(*full)

        # fake inputs with a (static) shape env: as dynamo hands them to inductor, which
        # then uses its on-disk FX graph cache (a later job skips the C++ compile)
        def trace_and_compile():
            fake_mode = FakeTensorMode(shape_env=ShapeEnv())
            fakes = [fake_mode.from_tensor(args[i], static_shapes=True) for i in present]
            with fake_mode:
                graph = make_fx(bound)(*fakes)
            return inductor_compile(graph, fakes)

        # a job owns 1 core; the wrapper in C++ (module docstring)
        with torch.no_grad(), inductor_config.patch(compile_threads=1, cpp_wrapper=CPP_WRAPPER):
            try:
                compiled = trace_and_compile()
            except Exception as err:  # only inductor's own codegen bug is retried
                if "KeyError" not in f"{type(err).__name__}: {err}":
                    raise
                log.warning("%s: inductor's C++ outer-loop fusion failed (%s); compiling again "
                            "without it", self.name, err)
                with _WithoutOuterLoopFusion():  # a fresh trace: the failed one is spent
                    compiled = trace_and_compile()
        self.cache[key] = compiled
        shapes = [k[0] for k in key if k is not None]
        log.info("compiled %s for %s in %.1f s", self.name, shapes, time.perf_counter() - start)
        if len(self.cache) == self.warn_after + 1:
            log.warning("%s: %d input signatures compiled, each a compilation of its own; an "
                        "input shape probably varies from call to call (the latest: %s)",
                        self.name, len(self.cache), shapes)
        return compiled


class _WithoutOuterLoopFusion:
    """Disable inductor's C++ outer-loop fusion while compiling.

    torch 2.13's ``CppScheduling.codegen_outer_loop_node`` raises ``KeyError``
    on some graphs whose fused loops read a buffer through a masked softmax
    (the padded GAT of ``train_graph: complete``): its local-buffer analysis
    asks for a read of a buffer it has already removed. Without that fusion
    (a performance pass only) the same graph compiles to the same maths.
    """

    def __enter__(self):
        from torch._inductor.codegen.cpp import CppScheduling

        self._saved = CppScheduling.can_fuse_vertical_outer_loop
        CppScheduling.can_fuse_vertical_outer_loop = lambda self, node1, node2: False
        return self

    def __exit__(self, *exc):
        from torch._inductor.codegen.cpp import CppScheduling

        CppScheduling.can_fuse_vertical_outer_loop = self._saved
        return False
