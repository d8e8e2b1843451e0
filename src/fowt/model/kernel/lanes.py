"""Trajectory lanes: the SIMD width of the kernels and stack work arrays.

Trajectories advance in groups of ``LANES`` that share the time grid; every per-trajectory quantity
is an array over the group's lanes, so the hot loops run as SIMD across trajectories. Work arrays
live on the stack, where LLVM knows they alias nothing, which is what lets those loops vectorize.
A lane's arithmetic never depends on the other lanes, so a trajectory's result is bitwise the
same whatever its position in a group.

The wave sums run over a group in blocks of lanes sized to the SIMD registers
(:data:`PRODUCT_BLOCK`, :data:`KINEMATICS_BLOCK`), so that their running values stay in registers.
"""

from __future__ import annotations

import numba
import numpy as np
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from fowt.model.kernel.jit import VECTOR_DOUBLES, inline_uncached
from fowt.model.kernel.layout import MAX_COMPONENTS

LANES = 16

#: Lanes of one pass of the phasor recurrence (:func:`fowt.model.kernel.wave_sums.wave_products`): its
#: 7 running values take two registers each, two independent chains that hide the latency of a
#: complex multiplication, and still nearly fit the 16 registers of AVX2.
PRODUCT_BLOCK = min(LANES, 2 * VECTOR_DOUBLES)
#: Lanes of one pass of the kinematics sums (:func:`fowt.model.kernel.wave_sums.wave_kinematics`): its
#: 14 running sums and depth factors take one register each; wider, they spill to memory.
KINEMATICS_BLOCK = min(LANES, VECTOR_DOUBLES)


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

    @inline_uncached
    def allocate() -> np.ndarray:
        return numba.carray(pointer(), (rows, LANES))

    return allocate


stack_6 = stack_allocator(6)
stack_7 = stack_allocator(7)
stack_8 = stack_allocator(8)
stack_9 = stack_allocator(9)
stack_12 = stack_allocator(12)
stack_28 = stack_allocator(28)
stack_components = stack_allocator(MAX_COMPONENTS)
