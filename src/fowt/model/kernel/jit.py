"""numba's settings and the compilation options of every kernel function, in one place.

Imported first by every kernel module, because two settings must be made before numba builds
its code generator (the user's environment variables win):

- ``SLP_VECTORIZE``: LLVM's SLP vectorizer turns the unrolled lane loops into SIMD;
- ``CPU_FEATURES``: 512-bit registers where the CPU has them (LLVM prefers 256 bits otherwise).

The options of every compiled function (:data:`OPTIONS`):

- ``cache=True``: the machine code is kept beside the sources, so later processes load it
  instead of compiling (once per checkout and machine). numba would judge a cached function fresh
  by its own file alone, but a kernel function inlines the other kernel modules and the model's
  constants: its cache is stamped with all of them (:func:`kernel_sources_digest`), so an edit to
  any of them recompiles instead of reusing stale code;
- ``error_model="numpy"``: a division by zero gives inf or nan as in NumPy instead of raising,
  which keeps the hot loops free of checks.

Small helpers are :data:`inline` (inlined in numba's IR, so the vectorizer sees the lane loops
whole); the RK4 group loop adds FMA contraction (``fastmath={"contract"}``, no reassociation) and
the batch driver ``parallel=True``.
"""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

import llvmlite.binding as llvm
import numba
import numba.core.caching as numba_caching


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

_KERNEL_DIR = Path(__file__).resolve().parent
#: What a compiled kernel function depends on: every kernel module and the model's constants.
KERNEL_SOURCES = (*sorted(_KERNEL_DIR.glob("*.py")), _KERNEL_DIR.parent / "constants.py")


@functools.cache
def kernel_sources_digest() -> bytes:
    """SHA-256 of :data:`KERNEL_SOURCES` (names and contents): the cache stamp of every kernel function."""
    digest = hashlib.sha256()
    for path in KERNEL_SOURCES:
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.digest()


class _KernelStamp:
    """Cache locator mixin: kernel functions are stamped with :func:`kernel_sources_digest`."""

    @classmethod
    def from_function(cls, py_func, py_file):
        if Path(py_file).resolve().parent != _KERNEL_DIR:
            return None
        return super().from_function(py_func, py_file)

    def get_source_stamp(self) -> bytes:
        return kernel_sources_digest()


def _install_kernel_locators() -> None:
    # recent numba names them without the leading underscore, older releases with it
    impl = getattr(numba_caching, "CacheImpl", None) or numba_caching._CacheImpl
    locators = [
        type(f"Kernel{base.__name__.lstrip('_')}", (_KernelStamp, base), {})
        for base in (
            getattr(numba_caching, "UserProvidedCacheLocator", None) or numba_caching._UserProvidedCacheLocator,
            getattr(numba_caching, "InTreeCacheLocator", None) or numba_caching._InTreeCacheLocator,
        )
    ]
    impl._locator_classes = [*locators, *impl._locator_classes]


_install_kernel_locators()

OPTIONS: dict[str, object] = {"cache": True, "error_model": "numpy"}


def jit(**extra: object):
    """``numba.njit`` with :data:`OPTIONS` and ``extra`` on top."""
    return numba.njit(**{**OPTIONS, **extra})


#: A small helper, inlined into its callers.
inline = jit(inline="always")
#: An inlined closure over a numba intrinsic (e.g. a stack allocator), which numba cannot cache.
inline_uncached = jit(inline="always", cache=False)
