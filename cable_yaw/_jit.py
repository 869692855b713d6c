"""The one numba decorator of the project.

``cache=True``: compiled once per machine, loaded in well under a second afterwards.
``error_model="numpy"``: a division by zero gives inf/nan (caught by the divergence checks) instead
of a Python exception, which removes a branch from every division in the hot path.
"""

from functools import partial

from numba import njit

jit = partial(njit, cache=True, error_model="numpy", fastmath={"contract", "arcp", "nsz"})
