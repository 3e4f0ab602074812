"""NLP solvers (IPOPT, FATROP) whose NLP functions are compiled C, built once per machine and cached on disk.

CasADi evaluates an NLP's functions (constraints, their Jacobian, the Lagrangian's Hessian) in its
virtual machine, and builds them anew in every process: for the minimum-time planner about 0.4 s
of symbolic work before the first solve. ``nlp_solver`` instead generates the functions' C code
(``generate_dependencies``), compiles it once into a shared library in the cache folder and loads
it (a few ms) in every later process. The file is named by a key of everything the code depends
on (the NLP's own expressions, by their serialisation: every formula and number in them; CasADi's
version; the solver, if not IPOPT; the compile flags; the platform), so a changed model, formula or
problem builds its own and an old one is never loaded for it. One process compiles a library at a time (a lock file
beside it); the others wait for it and load it.

Anything in the way (no C compiler, an unwritable cache folder, a failed compile, a file that does
not load or does not fit) falls back to CasADi's own evaluation of the same NLP, with one message
per cause and process: the results are the same, the first solve and each iteration are slower.

Environment: ``PUMA_GYM_CACHE_DIR`` (default: the folder puma_gym in ``XDG_CACHE_HOME``, else in the
home folder's .cache),
``CC`` (the compiler; default ``cc`` or ``gcc`` on the PATH), ``PUMA_GYM_COMPILE=0`` (never compile).
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import platform
import shlex
import shutil
import subprocess
import sys
import tempfile
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import casadi

# -O1: the same solve times as -O2 here (the solver's own work dominates), compiled in 2/3 of the time.
COMPILE_FLAGS = ("-fPIC", "-shared", "-O1")
COMPILE_TIMEOUT = 300.0  # s
_SAID: set[str] = set()
_FAILED: set[Path] = set()  # libraries this process could not have: not tried again


class CompileError(RuntimeError):
    """Why the compiled path cannot be used (the message says what to do)."""


def cache_dir() -> Path:
    """The folder the compiled libraries live in (``PUMA_GYM_CACHE_DIR``, else the user's cache)."""
    configured = os.environ.get("PUMA_GYM_CACHE_DIR")
    if configured:
        return Path(configured).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "puma_gym"


def compiler() -> list[str] | None:
    """The C compiler's command: ``CC`` (which may carry arguments, e.g. "ccache gcc"), else ``cc``
    or ``gcc`` on the PATH; None if there is none."""
    configured = shlex.split(os.environ.get("CC", ""))
    if configured:
        found = shutil.which(configured[0])
        return None if found is None else [found, *configured[1:]]
    found = shutil.which("cc") or shutil.which("gcc")
    return None if found is None else [found]


def fingerprint(nlp: dict[str, casadi.MX]) -> str:
    """The sha256 of the NLP's expressions (CasADi's serialisation of x, p -> f, g): every formula and
    number baked into them, so that a changed model or formula never loads an old library."""
    inputs = [nlp["x"], *([nlp["p"]] if "p" in nlp else [])]
    serialised = casadi.Function("nlp", inputs, [nlp["f"], nlp["g"]]).serialize()
    return hashlib.sha256(serialised.encode()).hexdigest()


def library_path(name: str, nlp: dict[str, casadi.MX], key: dict[str, Any]) -> Path:
    """Where the library of ``name`` for this NLP is cached: named by the NLP's ``fingerprint``, the
    caller's ``key``, CasADi's version, the compile flags and the platform."""
    identity = {**key, "nlp": fingerprint(nlp), "casadi": casadi.__version__, "flags": COMPILE_FLAGS,
                "platform": [sys.platform, platform.machine()]}  # fmt: skip
    text = json.dumps(identity, sort_keys=True, default=repr)
    return cache_dir() / "casadi" / f"{name}-{hashlib.sha256(text.encode()).hexdigest()[:20]}.so"


def nlp_solver(
    name: str, plugin: str, nlp: dict[str, casadi.MX], options: dict[str, Any], key: dict[str, Any]
) -> casadi.Function:
    """``casadi.nlpsol(name, plugin, nlp, options)``, its functions compiled and cached.

    ``plugin`` is CasADi's name of the solver ("ipopt", "fatrop"); ``key`` names the problem in the
    file's key (the NLP's own expressions are in it anyway, by ``fingerprint``); ``options`` are the
    solver's and CasADi's options. Falls back to CasADi's expanded evaluation of ``nlp`` (the same
    problem) with one ``RuntimeWarning`` per cause and process when the compiled library cannot be
    had; a key that failed is not tried again in the process.
    """
    if os.environ.get("PUMA_GYM_COMPILE", "1") != "0":
        try:
            # Another solver is in the key: each plugin generates its own set of functions (FATROP's
            # Hessian and Jacobian are not IPOPT's), so one's library cannot serve the other. IPOPT's
            # key is the one it always had, so that the libraries cached on a machine stay valid.
            path = library_path(name, nlp, key if plugin == "ipopt" else {**key, "solver": plugin})
        except RuntimeError as error:  # Path.home() without a home folder
            _say(f"no cache folder ({error}); set PUMA_GYM_CACHE_DIR{_FALLBACK}")
            path = None
        if path is not None and path not in _FAILED:
            solver = _compiled(name, plugin, path, nlp, options)
            if solver is not None:
                return solver
            _FAILED.add(path)
    return casadi.nlpsol(name, plugin, nlp, {**options, "expand": True})


def ipopt_solver(name: str, nlp: dict[str, casadi.MX], options: dict[str, Any], key: dict[str, Any]) -> casadi.Function:
    """``nlp_solver`` with IPOPT: ``casadi.nlpsol(name, "ipopt", nlp, options)``, compiled and cached."""
    return nlp_solver(name, "ipopt", nlp, options, key)


def _compiled(
    name: str, plugin: str, path: Path, nlp: dict[str, casadi.MX], options: dict[str, Any]
) -> casadi.Function | None:
    """The solver of the library at ``path``, compiled first if it is missing or does not load; None
    (and a message) if it cannot be had."""
    try:
        if path.exists():
            try:
                return _load(name, plugin, path, nlp, options)
            except CompileError as broken:  # corrupt, truncated, another problem's: built anew, replacing it
                _say(f"the cached planner library {path} does not load ({broken}); rebuilding it")
        before = _modified(path)
        with _locked(path):
            # Another process may have built it (replaced the file) while this one waited for the lock.
            if path.exists() and _modified(path) != before:
                return _load(name, plugin, path, nlp, options)
            _compile(name, plugin, nlp, options, path)
            return _load(name, plugin, path, nlp, options)
    except CompileError as why:
        _say(f"{why}{_FALLBACK}")
    except OSError as error:  # the cache folder changed under us (a file removed, a disk full)
        _say(f"the cache folder {path.parent} failed ({error}){_FALLBACK}")
    return None


_FALLBACK = "; the planner evaluates its NLP in CasADi's virtual machine instead (slower)"


def _modified(path: Path) -> int:
    """The library's modification time, ns (0: it is not there)."""
    try:
        return path.stat().st_mtime_ns
    except OSError:  # missing, or its folder cannot exist (the lock then says why)
        return 0


@contextlib.contextmanager
def _locked(path: Path) -> Iterator[None]:
    """An exclusive lock on ``path``'s build (a lock file beside it): one process compiles a key at a
    time, the others wait and load its library."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        handle = open(path.with_suffix(".lock"), "w")  # noqa: SIM115 (held until the build is done)
    except OSError as error:
        raise CompileError(f"the cache folder {path.parent} is not writable ({error.strerror})") from None
    try:
        fcntl.flock(handle, fcntl.LOCK_EX)
        yield
    finally:
        handle.close()  # releases the lock


def _load(name: str, plugin: str, path: Path, nlp: dict[str, casadi.MX], options: dict[str, Any]) -> casadi.Function:
    try:
        solver = casadi.nlpsol(name, plugin, str(path), options)
    except RuntimeError as error:
        raise CompileError(str(error).strip().splitlines()[-1][:200]) from None
    # A library of another problem would load too: its sizes must be this one's.
    expected = {"x": nlp["x"].numel(), "p": nlp["p"].numel() if "p" in nlp else 0, "g": nlp["g"].numel()}
    found = {"x": solver.size1_in("x0"), "p": solver.size1_in("p"), "g": solver.size1_out("g")}
    if found != expected:
        raise CompileError(f"its sizes {found} are not the problem's {expected}")
    return solver


def _compile(name: str, plugin: str, nlp: dict[str, casadi.MX], options: dict[str, Any], path: Path) -> None:
    """Generate and compile the solver's library into ``path`` (written whole or not at all, replacing any)."""
    try:
        # Not expanded: the MX graph keeps a mapped function a loop in C (expanded, its N copies
        # take minutes to compile).
        generator = casadi.nlpsol(name, plugin, nlp, options)
    except RuntimeError as error:
        raise CompileError(f"CasADi could not generate the C code ({str(error).strip()[-200:]})") from None
    # What generate_dependencies writes (the oracle and the functions the solver calls), into our folder
    # rather than the working directory.
    functions = [generator.oracle(), *(generator.get_function(d) for d in generator.get_function())]
    _build(name, functions, path)


def compiled_function(function: casadi.Function, key: dict[str, Any]) -> casadi.Function:
    """``function`` (a CasADi Function, e.g. a controller's model) as compiled C, built once per
    machine and cached like the planners' libraries; falls back to ``function`` itself (CasADi's
    virtual machine: the same numbers, slower) with one ``RuntimeWarning`` per cause and process."""
    if os.environ.get("PUMA_GYM_COMPILE", "1") == "0":
        return function
    name = function.name()
    try:
        identity = {**key, "function": hashlib.sha256(function.serialize().encode()).hexdigest(),
                    "casadi": casadi.__version__, "flags": COMPILE_FLAGS,
                    "platform": [sys.platform, platform.machine()]}  # fmt: skip
        digest = hashlib.sha256(json.dumps(identity, sort_keys=True, default=repr).encode()).hexdigest()[:20]
        path = cache_dir() / "casadi" / f"{name}-{digest}.so"
    except RuntimeError as error:  # Path.home() without a home folder
        _say(f"no cache folder ({error}); set PUMA_GYM_CACHE_DIR{_FUNCTION_FALLBACK}")
        return function
    if path in _FAILED:
        return function
    try:
        if not path.exists():
            with _locked(path):
                if not path.exists():
                    _build(name, [function], path)
        try:
            loaded = casadi.external(name, str(path))
        except RuntimeError as error:
            raise CompileError(str(error).strip().splitlines()[-1][:200]) from None
        shapes = [(function.size_in(i), loaded.size_in(i)) for i in range(function.n_in())]
        if loaded.n_in() != function.n_in() or any(mine != theirs for mine, theirs in shapes):
            raise CompileError("its inputs are not the function's")
        return loaded
    except CompileError as why:
        _say(f"{why}{_FUNCTION_FALLBACK}")
    except OSError as error:
        _say(f"the cache folder {path.parent} failed ({error}){_FUNCTION_FALLBACK}")
    _FAILED.add(path)
    return function


_FUNCTION_FALLBACK = "; the function is evaluated in CasADi's virtual machine instead (slower)"


def _build(name: str, functions: list[casadi.Function], path: Path) -> None:
    """Generate ``functions``' C code and compile it into ``path`` (written whole or not at all,
    replacing any); a ``CompileError`` saying why it could not."""
    command = compiler()
    if command is None:
        raise CompileError("no C compiler found (install gcc, or set CC)")
    try:
        work = Path(tempfile.mkdtemp(prefix="build-", dir=path.parent))
    except OSError as error:
        raise CompileError(f"the cache folder {path.parent} is not writable ({error.strerror})") from None
    try:
        source = work / f"{name}.c"
        try:
            code = casadi.CodeGenerator(source.name, {"with_header": False})
            for function in functions:
                code.add(function)
            code.generate(f"{work}{os.sep}")
        except RuntimeError as error:
            raise CompileError(f"CasADi could not generate the C code ({str(error).strip()[-200:]})") from None
        built = work / path.name
        try:
            result = subprocess.run(
                [*command, *COMPILE_FLAGS, str(source), "-o", str(built)],
                capture_output=True,
                text=True,
                timeout=COMPILE_TIMEOUT,
            )
        except (OSError, subprocess.TimeoutExpired) as error:
            raise CompileError(f"the C compiler {command[0]} did not run ({error})") from None
        if result.returncode != 0:
            raise CompileError(f"the C compiler {command[0]} failed: {result.stderr.strip()[-300:]}")
        os.replace(built, path)  # atomic: a process that loads it meanwhile sees the old file or the new
    except OSError as error:
        raise CompileError(f"the cache folder {path.parent} is not writable ({error.strerror})") from None
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _say(message: str) -> None:
    """Warn once per message and process."""
    if message not in _SAID:
        _SAID.add(message)
        warnings.warn(message, RuntimeWarning, stacklevel=3)
