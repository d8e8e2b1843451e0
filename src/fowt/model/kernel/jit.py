"""numba's settings and the compilation options of every kernel function, in one place.

Imported first by every kernel module, because two settings must be made before numba builds
its code generator (the user's environment variables win):

- ``SLP_VECTORIZE``: LLVM's SLP vectorizer turns the unrolled lane loops into SIMD;
- ``CPU_FEATURES``: 512-bit registers where the CPU has them (LLVM prefers 256 bits otherwise).

The options of every compiled function (:data:`OPTIONS`):

- ``cache=True``: the machine code is kept beside the sources, so later processes load it
  instead of compiling (≈ 1 min once per checkout);
- ``error_model="numpy"``: a division by zero gives inf or nan as in NumPy instead of raising,
  which keeps the hot loops free of checks.

Small helpers are :data:`inline` (inlined in numba's IR, so the vectorizer sees the lane loops
whole); the RK4 group loop adds FMA contraction (``fastmath={"contract"}``, no reassociation) and
the batch driver ``parallel=True``.
"""

from __future__ import annotations

import os

import llvmlite.binding as llvm
import numba


def _configure_numba() -> None:
    if "NUMBA_SLP_VECTORIZE" not in os.environ:
        numba.config.SLP_VECTORIZE = 1
    if "NUMBA_CPU_FEATURES" not in os.environ:
        features = llvm.get_host_cpu_features().flatten()
        if "+avx512f" in features.split(","):
            numba.config.CPU_FEATURES = features + ",-prefer-256-bit"


_configure_numba()


def _vector_doubles() -> int:
    """float64 values per SIMD register of the CPU numba compiles for (its feature string, as configured)."""
    features = (numba.config.CPU_FEATURES or llvm.get_host_cpu_features().flatten()).split(",")
    if "+avx512f" in features and "+prefer-256-bit" not in features:
        return 8
    return 4 if "+avx" in features else 2


#: float64 values per SIMD register: the wave sums size their lane blocks by it.
VECTOR_DOUBLES = _vector_doubles()

OPTIONS: dict[str, object] = {"cache": True, "error_model": "numpy"}


def jit(**extra: object):
    """``numba.njit`` with :data:`OPTIONS` and ``extra`` on top."""
    return numba.njit(**{**OPTIONS, **extra})


#: A small helper, inlined into its callers.
inline = jit(inline="always")
#: An inlined closure over a numba intrinsic (e.g. a stack allocator), which numba cannot cache.
inline_uncached = jit(inline="always", cache=False)
