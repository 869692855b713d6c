"""The numba decorators of the project, and the two rules that make its compiled code reproducible.

``jit``, for the kernels of the hot path (plant, integrator, controllers, the closed loop):

* ``cache=True``: compiled once per machine, loaded in well under a second afterwards;
* ``error_model="numpy"``: a division by zero gives inf/nan (caught by the divergence checks)
  instead of a Python exception, which removes a branch from every division;
* ``_nrt=False``: no reference counting. These kernels never allocate (every array is made by
  the caller), so numba's runtime has nothing to manage; with it, every array argument and every
  array field of a NamedTuple read costs an atomic increment/decrement pair per call.

``jit_alloc``: the same for the few compiled helpers that return new arrays (analysis, tests).

**Self-contained kernels** (:class:`_SelfContainedLibrary`). numba links a copy of every callee
into each caller's LLVM module and optimises the whole; with ``fastmath`` "contract" the copy
fuses multiply-adds differently from the callee compiled on its own (other inlining, other
instruction order). numba marks the copies ``linkonce_odr`` (weak in the object file), so at run
time the JIT linker binds a caller to the callee's *standalone* code if that was loaded into the
process first -- always in a process that compiles (compiling a caller compiles its callees), and
in a warm process only if the callee happened to be called on its own before -- and to the
caller's own copy otherwise. The bits of a run then depended on the process's history (a cold
cache gave other results than a warm one). Here the copies are made internal after optimisation,
so every compiled function always runs the code it was optimised with, whatever else is loaded.
The IR that other callers link in (numba's "module for linking") is unchanged, so the generated
code, and every result, is the same as a warm process gave before.

**Caches keyed on the kernel sources** (:class:`_KernelSourcesLocator`). numba stamps each cached
function with its own source file only; a caller that inlined an edited helper of another file
(geometry.py) would load its old code. The stamp here also holds :data:`KERNEL_SOURCES_HASH`, a
hash of every module that defines kernels and of the package modules they import (their constants
are frozen into the compiled code), and the text of the generated controller dispatch
(:mod:`cable_yaw.control.dispatch`), so an edit to any of them recompiles every kernel. The cache
files stay where numba puts them (``NUMBA_CACHE_DIR`` if set, else ``__pycache__`` beside the
source if writable, else the user cache directory), so ``make clean-cache`` still clears them.
"""

from __future__ import annotations

import hashlib
import re
from functools import partial
from pathlib import Path

from llvmlite import binding as ll
from numba import njit
from numba.core import caching, codegen, errors, types
from numba.core.registry import CPUDispatcher, cpu_target

from cable_yaw.registry import dispatch_source


def _caching(name: str):
    """numba's cache class ``name`` (public since numba 0.62, ``_name`` before)."""
    return getattr(caching, name, None) or getattr(caching, "_" + name)


_PACKAGE = Path(__file__).resolve().parent
# module-level imports only: an import inside a Python function feeds no kernel's globals
_IMPORT = re.compile(
    r"^(?:from\s+(cable_yaw[\w.]*)\s+import\s+(?:\(([^)]*)\)|([\w \t,]+))|import\s+(cable_yaw[\w.]*))", re.M
)  # the names of a plain ``from ... import`` end with its line (else the next import is swallowed)


def _module_file(name: str) -> Path | None:
    """The source file of package module ``name`` (``cable_yaw.a.b``), or None."""
    base = _PACKAGE.joinpath(*name.split(".")[1:])
    for f in (base.with_suffix(".py") if base != _PACKAGE else None, base / "__init__.py"):
        if f is not None and f.is_file():
            return f
    return None


def _imported_files(text: str) -> set[Path]:
    """The package modules that ``text`` imports at module level (a name imported from a package
    is its submodule if there is one, else the package's ``__init__``)."""
    out = set()
    for m in _IMPORT.finditer(text):
        if m.group(4):
            out.add(_module_file(m.group(4)))
            continue
        names = m.group(3) if m.group(2) is None else re.sub(r"#[^\n]*", "", m.group(2))
        for name in names.split(","):
            if not name.strip():
                continue
            name = name.split(" as ")[0].strip()
            out.add(_module_file(f"{m.group(1)}.{name}") or _module_file(m.group(1)))
    return out - {None}


def kernel_sources() -> list[Path]:
    """The modules that define compiled functions (they import this module) and, transitively,
    the package modules they import at module level (their constants are frozen into the
    compiled code); sorted."""
    # not __pycache__: the generated dispatch (control/dispatch.py) may be written there
    files = (f for f in _PACKAGE.rglob("*.py") if "__pycache__" not in f.relative_to(_PACKAGE).parts)
    texts = {f: f.read_text(encoding="utf-8") for f in files}
    todo = [f for f, t in texts.items() if "cable_yaw._jit import" in t]
    seen = set(todo) | {Path(__file__).resolve()}
    while todo:
        for f in _imported_files(texts[todo.pop()]):
            if f not in seen and f in texts:
                seen.add(f)
                todo.append(f)
    return sorted(seen)


def _hash_sources(files: list[Path], generated: tuple[str, ...] = ()) -> str:
    h = hashlib.sha256()
    for f in files:
        h.update(f.relative_to(_PACKAGE).as_posix().encode() + b"\0" + f.read_bytes() + b"\0")
    for text in generated:
        h.update(b"generated\0" + text.encode() + b"\0")
    return h.hexdigest()


KERNEL_SOURCES_HASH = _hash_sources(kernel_sources(), (dispatch_source(),))


class _KernelSourcesStamp:
    """Locator mixin: only for the package's files; the source stamp includes the kernel hash."""

    @classmethod
    def from_function(cls, py_func, py_file):
        try:
            Path(py_file).resolve().relative_to(_PACKAGE)
        except (ValueError, OSError):
            return None  # another package's function: numba's own locators
        return super().from_function(py_func, py_file)

    def get_source_stamp(self):
        return (super().get_source_stamp(), KERNEL_SOURCES_HASH)


class _UserDirLocator(_KernelSourcesStamp, _caching("UserProvidedCacheLocator")):
    pass


class _InTreeLocator(_KernelSourcesStamp, _caching("InTreeCacheLocator")):
    pass


class _UserWideLocator(_KernelSourcesStamp, _caching("UserWideCacheLocator")):
    pass


_KernelSourcesLocator = (_UserDirLocator, _InTreeLocator, _UserWideLocator)
if _caching("CacheImpl")._locator_classes[0] is not _UserDirLocator:  # once per process
    _caching("CacheImpl")._locator_classes[:0] = _KernelSourcesLocator


class _SelfContainedLibrary(codegen.JITCodeLibrary):
    """A JIT code library whose linked-in callee copies bind locally (see the module docstring)."""

    def _finalize_final_module(self):
        if self._shared_module is None:  # compiled here (not loaded from a cache)
            # what later callers link in: numba's own rule, taken before the copies are internalised
            shared = self._final_module.clone()
            for fn in shared.functions:
                if not fn.is_declaration and fn.linkage == ll.Linkage.external:
                    fn.linkage = "linkonce_odr"
            self._shared_module = shared
            for fn in self._final_module.functions:
                if not fn.is_declaration and fn.linkage == ll.Linkage.linkonce_odr:
                    fn.linkage = "internal"
        super()._finalize_final_module()


def _install_library_class() -> None:
    cg = cpu_target.target_context.codegen()
    if type(cg)._library_class is not _SelfContainedLibrary:
        type(cg)._library_class = _SelfContainedLibrary


_install_library_class()


class _PlainIntsFirstDispatcher(CPUDispatcher):
    """A dispatcher that, called from compiled code with constant integer arguments, compiles for
    their plain types first (``int64``, not ``Literal[int](3)``), and for the literal types only
    if that fails to type. numba's own rule for its overloads, applied to ours: otherwise every
    distinct constant (``load3(y, 0)``, ``load3(y, 3)``, ``row3(a, 2)``, ...) is a specialisation
    of its own, compiled and cached separately (a fifth of the kernels compiled by a cold run).
    Callers link a copy of the callee and optimise it with the constant propagated, so the
    generated code is the one the literal specialisation gave."""

    def get_call_template(self, args, kws):
        plain = tuple(types.unliteral(a) for a in args)
        if plain != tuple(args) and not kws:
            try:
                return super().get_call_template(plain, kws)
            except errors.TypingError:
                pass  # the kernel needs a constant (a tuple index, ...): specialise on it
        return super().get_call_template(args, kws)


def _decorator(**options):
    """``njit(**options)`` with :class:`_PlainIntsFirstDispatcher` (``@jit`` and ``@jit(...)``)."""

    def decorate(fn=None, **more):
        if fn is None:
            return partial(decorate, **more)
        dispatcher = njit(**options, **more)(fn)
        if type(dispatcher) is CPUDispatcher:  # not under NUMBA_DISABLE_JIT (a plain function)
            dispatcher.__class__ = _PlainIntsFirstDispatcher  # same layout: one method added
        return dispatcher

    return decorate


_OPTIONS = {"cache": True, "error_model": "numpy", "fastmath": {"contract", "arcp", "nsz"}}
jit = _decorator(**_OPTIONS, _nrt=False)
jit_alloc = _decorator(**_OPTIONS)
