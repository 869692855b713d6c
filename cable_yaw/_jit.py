"""The numba decorators of the project.

``jit``, for the kernels of the hot path (plant, integrator, controllers, the closed loop):

* ``cache=True``: compiled once per machine, loaded in well under a second afterwards;
* ``error_model="numpy"``: a division by zero gives inf/nan (caught by the divergence checks)
  instead of a Python exception, which removes a branch from every division;
* ``_nrt=False``: no reference counting. These kernels never allocate (every array is made by
  the caller), so numba's runtime has nothing to manage; with it, every array argument and every
  array field of a NamedTuple read costs an atomic increment/decrement pair per call.

``jit_alloc``: the same for the few compiled helpers that return new arrays (analysis, tests).
"""

from functools import partial

from numba import njit

_OPTIONS = {"cache": True, "error_model": "numpy", "fastmath": {"contract", "arcp", "nsz"}}
jit = partial(njit, **_OPTIONS, _nrt=False)
jit_alloc = partial(njit, **_OPTIONS)
