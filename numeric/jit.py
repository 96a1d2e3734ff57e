"""Machine code for tapes: numba compilation with an on-disk cache of the generated source.

numba cannot cache a function made by ``exec`` (``cache=True`` raises for code without a source
file), and compiling a Taylor stance integrator costs 1-2 s per fresh process.  So the generated
source is written to a content-hashed ``.py`` file in a cache folder and imported from there:
numba's ``cache=True`` then stores the machine code next to it (``__pycache__``) and a later
process only loads it.

Cache folder: ``$SYMFACTOR_CACHE`` if set, else ``$XDG_CACHE_HOME/symfactor/jit`` (default
``~/.cache/symfactor/jit``), created with mode ``0700``; if that is not a writable folder owned
by this user, ``<tmp>/symfactor-jit-<uid>`` (same checks), else a fresh private temporary folder
(no reuse across processes).  A file's name carries the SHA-256 of its source together with the
numba, numpy and Python versions, so a changed generator or library never meets stale code; files
are written atomically (temporary file + ``os.replace``).

numba is imported lazily, on the first compilation.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import importlib.util
import inspect
import marshal
import os
import stat
import sys
import tempfile
import threading
from pathlib import Path

from symfactor.symbolic.errors import SymfactorError

__all__ = ["cache_dir", "load_source", "njit_module", "stance_kernels", "flight_kernels", "callbacks", "cached_code", "JitUnavailable"]

_LOCK = threading.Lock()
_MODULES: dict = {}
_DIR: list = []


class JitUnavailable(SymfactorError, RuntimeError):
    """numba is not importable, so the float64 machine-code path cannot run."""


def _usable(path: Path) -> bool:
    """``path`` is a real folder (not a symlink) owned by this user and writable by it."""
    try:
        path.mkdir(mode=0o700, parents=True, exist_ok=True)
        st = os.lstat(path)
    except OSError:
        return False
    if not stat.S_ISDIR(st.st_mode):
        return False
    if hasattr(os, "getuid") and st.st_uid != os.getuid():
        return False
    return os.access(path, os.W_OK | os.X_OK)


def cache_dir() -> Path:
    """The folder holding generated sources and numba's cache (see module docstring)."""
    if _DIR:
        return _DIR[0]
    env = os.environ.get("SYMFACTOR_CACHE")
    if env:
        candidates = [Path(env).expanduser()]
    else:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        candidates = [Path(base) / "symfactor" / "jit"]
    uid = os.getuid() if hasattr(os, "getuid") else "user"
    candidates.append(Path(tempfile.gettempdir()) / f"symfactor-jit-{uid}")
    for c in candidates:
        if _usable(c):
            _DIR.append(c)
            return c
    d = Path(tempfile.mkdtemp(prefix="symfactor-jit-"))
    _DIR.append(d)
    return d


_CODE: dict = {}


def cached_code(key: str, make_source, filename: str):
    """The Python code object of generated source, compiled once per machine.

    ``key`` identifies the source completely (e.g. the generator's hash and the tape's loop
    source); ``make_source()`` builds it on a miss.  Code objects are kept in
    ``<cache_dir>/py/<sha256>.marshal`` (the key includes the Python version, since marshal
    data is version-specific); an unreadable or corrupt file is rebuilt.  No numba involved:
    this serves the MPFR tapes, whose unrolled code costs more to generate and ``compile``
    than to run for a short computation.
    """
    digest = hashlib.sha256((sys.version + "\n" + key).encode()).hexdigest()[:32]
    code = _CODE.get(digest)
    if code is not None:
        return code
    folder = cache_dir() / "py"
    path = folder / f"{digest}.marshal"
    try:
        code = marshal.loads(path.read_bytes())
        if not hasattr(code, "co_code"):
            raise ValueError("not a code object")
    except (OSError, ValueError, EOFError, TypeError):
        code = compile(make_source(), filename, "exec")
        try:
            folder.mkdir(mode=0o700, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix=".marshal")
            with os.fdopen(fd, "wb") as fh:
                fh.write(marshal.dumps(code))
            os.replace(tmp, path)
        except OSError:
            pass  # a cache that cannot be written only costs the compilation next time
    if len(_CODE) > 512:
        _CODE.clear()
    _CODE[digest] = code
    return code


def _versions() -> str:
    import numba
    import numpy

    return f"numba {numba.__version__} numpy {numpy.__version__} python {sys.version.split()[0]}"


def load_source(source: str, prefix: str):
    """Import ``source`` (Python text) from a content-hashed file in :func:`cache_dir`; cached per process.

    Raises
    ------
    JitUnavailable
        numba cannot be imported.
    """
    try:
        versions = _versions()
    except ImportError as exc:  # pragma: no cover - numba is a declared dependency
        raise JitUnavailable(f"numba is not importable ({exc}); install numba for the float64 path") from None
    digest = hashlib.sha256((versions + "\n" + source).encode()).hexdigest()[:24]
    name = f"symfactor_jit_{prefix}_{digest}"
    with _LOCK:
        mod = _MODULES.get(name)
        if mod is not None:
            return mod
        folder = cache_dir()
        path = folder / f"{name}.py"
        if not path.exists() or path.read_text() != source:
            fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix=".py")
            try:
                with os.fdopen(fd, "w") as fh:
                    fh.write(source)
                os.replace(tmp, path)
            except BaseException:
                if os.path.exists(tmp):
                    os.unlink(tmp)
                raise
        spec = importlib.util.spec_from_file_location(name, path)
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        try:
            spec.loader.exec_module(mod)
        except BaseException:
            sys.modules.pop(name, None)
            raise
        _MODULES[name] = mod
        return mod


def _decorate(src: str) -> str:
    """Put ``@njit(cache=True)`` before every top-level ``def`` of ``src``."""
    out = []
    for line in src.splitlines():
        if line.startswith("def "):
            out.append("@njit(cache=True)")
        out.append(line)
    return "\n".join(out) + "\n"


#: numba intrinsics calling a generated C callback (:mod:`.codegen_float`) through its address.
_CALL_PRELUDE = '''
from llvmlite import ir as _ir
from numba import types as _types
from numba.extending import intrinsic as _intrinsic


@_intrinsic
def _call_ode(typingctx, addr, x, order, c, K):
    """``f(x.data, order, c.data, K.data)`` for the C callback at ``addr`` (ODE tape signature)."""
    sig = _types.void(addr, x, order, c, K)

    def codegen(context, builder, signature, args):
        xd = context.make_array(signature.args[1])(context, builder, args[1]).data
        cd = context.make_array(signature.args[3])(context, builder, args[3]).data
        kd = context.make_array(signature.args[4])(context, builder, args[4]).data
        fnty = _ir.FunctionType(_ir.VoidType(), [xd.type, _ir.IntType(64), cd.type, kd.type])
        builder.call(builder.inttoptr(args[0], fnty.as_pointer()), [xd, args[2], cd, kd])
        return context.get_dummy_value()

    return sig, codegen


@_intrinsic
def _call_map(typingctx, addr, x, out, K):
    """``f(x.data, out.data, K.data)`` for the C callback at ``addr`` (map tape signature)."""
    sig = _types.void(addr, x, out, K)

    def codegen(context, builder, signature, args):
        xd = context.make_array(signature.args[1])(context, builder, args[1]).data
        od = context.make_array(signature.args[2])(context, builder, args[2]).data
        kd = context.make_array(signature.args[3])(context, builder, args[3]).data
        fnty = _ir.FunctionType(_ir.VoidType(), [xd.type, od.type, kd.type])
        builder.call(builder.inttoptr(args[0], fnty.as_pointer()), [xd, od, kd])
        return context.get_dummy_value()

    return sig, codegen
'''


def njit_module(module, prefix: str, prelude: str = ""):
    """``module``'s source with every top-level function ``numba.njit(cache=True)``-compiled, imported.

    The module must be plain Python in numba's subset; ``from numba import njit`` and
    ``prelude`` (e.g. intrinsics the functions call) are put in front of it.
    """
    src = inspect.getsource(module)
    return load_source("from numba import njit\n" + prelude + "\n" + _decorate(src), prefix)


@functools.cache
def _kernels(module: str, prefix: str):
    mod = importlib.import_module(f"{__package__}.{module}")
    return njit_module(mod, prefix, _CALL_PRELUDE)


def stance_kernels():
    """The float64 stance integrator :mod:`symfactor.numeric.float_stance`, compiled (once per machine)."""
    return _kernels("float_stance", "stance")


def flight_kernels():
    """The float64 flight factor :mod:`symfactor.numeric.float_flight`, compiled (once per machine)."""
    return _kernels("float_flight", "flight")


def callbacks(functions, prefix: str = "tape") -> dict:
    """Compile generated functions as numba C callbacks (``cfunc(cache=True)``); their addresses.

    Parameters
    ----------
    functions : sequence of (name, source, signature)
        ``source`` defines ``name`` (plain Python using ``math`` and ``carray``); ``signature``
        is the text of a numba signature in terms of ``types`` (see
        :data:`symfactor.numeric.codegen_float.ODE_SIGNATURE`).

    Returns
    -------
    dict
        ``name -> (address, cfunc object)``; keep the object alive while the address is used.
    """
    parts = ["import math", "from numba import cfunc, carray, types", ""]
    for name, source, sig in functions:
        parts.append(f"@cfunc({sig}, cache=True)")
        parts.append(source)
    mod = load_source("\n".join(parts) + "\n", prefix)
    return {name: (getattr(mod, name).address, getattr(mod, name)) for name, _s, _g in functions}
