"""Checks of the build tools a study needs, cheap enough for DAG-parse time.

This module imports nothing but the standard library (no torch), so
``workflow/rules/common.smk`` can call it while Snakemake parses the DAG.
"""

from __future__ import annotations

import os
import shutil

__all__ = ["check_compiler"]


def check_compiler() -> str:
    """The C++ compiler torch inductor will use; raise a clear error when there is none.

    Returns:
        The compiler's path (the first of ``$CXX``, ``c++``, ``g++``, ``clang++`` on PATH).

    Raises:
        RuntimeError: No C++ compiler on PATH.
    """
    for name in (os.environ.get("CXX"), "c++", "g++", "clang++"):
        if name and shutil.which(name):
            return str(shutil.which(name))
    raise RuntimeError(
        "train.compile: true needs a C++ compiler for torch inductor, and none of $CXX, c++, "
        "g++, clang++ is on PATH; install one (e.g. apt install g++) or set train.compile: false"
    )
