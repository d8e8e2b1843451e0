"""Trajectory lanes: the SIMD width of the kernels, numba's vectorizer settings and stack work arrays.

Trajectories advance in groups of ``LANES`` that share the time grid; every per-trajectory quantity
is an array over the group's lanes, so the hot loops run as SIMD across trajectories. Work arrays
live on the stack, where LLVM knows they alias nothing, which is what lets those loops vectorize.
A lane's arithmetic never depends on the other lanes, so a trajectory's result is bitwise the
same whatever its position in a group.
"""

from __future__ import annotations

import os

import llvmlite.binding as llvm
import numba
import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

LANES = 16
MAX_COMPONENTS = 1024


def _configure_numba() -> None:
    """Let LLVM vectorize the unrolled lane loops (SLP) and use 512-bit registers where the CPU has them.

    Both must be set before numba builds its code generator; the user's environment variables win.
    """
    if "NUMBA_SLP_VECTORIZE" not in os.environ:
        numba.config.SLP_VECTORIZE = 1
    if "NUMBA_CPU_FEATURES" not in os.environ:
        features = llvm.get_host_cpu_features().flatten()
        if "+avx512f" in features.split(","):
            numba.config.CPU_FEATURES = features + ",-prefer-256-bit"


_configure_numba()

# Parameter vector layout (float64), built by fowt.model.integrate.kernel_parameters.


def stack_allocator(rows: int):
    """An inlined function returning a (rows, LANES) float64 work array on the caller's stack.

    LLVM knows a stack array aliases nothing, which is what lets the lane loops vectorize.
    """
    size = rows * LANES

    @intrinsic
    def pointer(typingctx):
        def codegen(context, builder, signature, args):
            return cgutils.alloca_once(
                builder, context.get_value_type(types.float64), size=context.get_constant(types.intp, size)
            )

        return types.CPointer(types.float64)(), codegen

    @njit(error_model="numpy", inline="always")
    def allocate() -> np.ndarray:
        return numba.carray(pointer(), (rows, LANES))

    return allocate


stack_6 = stack_allocator(6)
stack_7 = stack_allocator(7)
stack_8 = stack_allocator(8)
stack_9 = stack_allocator(9)
stack_12 = stack_allocator(12)
stack_components = stack_allocator(MAX_COMPONENTS)
