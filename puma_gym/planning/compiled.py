"""IPOPT solvers whose NLP functions are compiled C, built once per machine and cached on disk.

CasADi evaluates an NLP's functions (constraints, their Jacobian, the Lagrangian's Hessian) in its
virtual machine, and builds them anew in every process: for the minimum-time planner about 0.4 s
of symbolic work before the first solve. ``ipopt_solver`` instead generates the functions' C code
(``generate_dependencies``), compiles it once into a shared library in the cache folder and loads
it (a few ms) in every later process. The file is named by a key of everything the code depends
on (the caller's key: the robot and the problem's structure; CasADi's version; this module's
compile flags), so a changed model or problem builds its own and an old one is never loaded for it.

Anything in the way (no C compiler, an unwritable cache folder, a failed compile, a file that does
not load or does not fit) falls back to CasADi's own evaluation of the same NLP, with one message
per cause and process: the results are the same, the first solve and each iteration are slower.

Environment: ``PUMA_GYM_CACHE_DIR`` (default: the folder puma_gym in ``XDG_CACHE_HOME``, else in the
home folder's .cache),
``CC`` (the compiler; default ``cc`` or ``gcc`` on the PATH), ``PUMA_GYM_COMPILE=0`` (never compile).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import tempfile
import warnings
from pathlib import Path
from typing import Any

import casadi

# -O1: the same solve times as -O2 here (the solver's own work dominates), compiled in 2/3 of the time.
COMPILE_FLAGS = ("-fPIC", "-shared", "-O1")
COMPILE_TIMEOUT = 300.0  # s
_SAID: set[str] = set()


class CompileError(RuntimeError):
    """Why the compiled path cannot be used (the message says what to do)."""


def cache_dir() -> Path:
    """The folder the compiled libraries live in (``PUMA_GYM_CACHE_DIR``, else the user's cache)."""
    configured = os.environ.get("PUMA_GYM_CACHE_DIR")
    if configured:
        return Path(configured).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "puma_gym"


def compiler() -> str | None:
    """The C compiler to use: ``CC``, else ``cc`` or ``gcc`` on the PATH; None if there is none."""
    configured = os.environ.get("CC")
    if configured:
        return shutil.which(configured)
    return shutil.which("cc") or shutil.which("gcc")


def library_path(name: str, key: dict[str, Any]) -> Path:
    """Where the library of ``name`` for ``key`` is cached."""
    text = json.dumps({**key, "casadi": casadi.__version__, "flags": COMPILE_FLAGS}, sort_keys=True, default=repr)
    return cache_dir() / "casadi" / f"{name}-{hashlib.sha256(text.encode()).hexdigest()[:20]}.so"


def ipopt_solver(name: str, nlp: dict[str, casadi.MX], options: dict[str, Any], key: dict[str, Any]) -> casadi.Function:
    """``casadi.nlpsol(name, "ipopt", nlp, options)``, its functions compiled and cached under ``key``.

    ``key`` must hold everything the NLP's expressions depend on besides their inputs (numbers
    baked into them, the structure); ``options`` are IPOPT's and CasADi's solver options (not the
    functions'). Falls back to CasADi's expanded evaluation of ``nlp`` (the same problem) with one
    ``RuntimeWarning`` per cause when the compiled library cannot be had.
    """
    if os.environ.get("PUMA_GYM_COMPILE", "1") != "0":
        path = library_path(name, key)
        try:
            return _load(name, path, nlp, options)
        except CompileError as missing:
            if path.exists():  # there but unusable (corrupt, truncated, another problem's): build it anew
                _say(f"the cached planner library {path} does not load ({missing}); rebuilding it")
                path.unlink(missing_ok=True)
            try:
                _compile(name, nlp, options, path)
                return _load(name, path, nlp, options)
            except CompileError as why:
                _say(f"{why}; the planner evaluates its NLP in CasADi's virtual machine instead (slower)")
    return casadi.nlpsol(name, "ipopt", nlp, {**options, "expand": True})


def _load(name: str, path: Path, nlp: dict[str, casadi.MX], options: dict[str, Any]) -> casadi.Function:
    if not path.exists():
        raise CompileError("not built yet")
    try:
        solver = casadi.nlpsol(name, "ipopt", str(path), options)
    except RuntimeError as error:
        raise CompileError(str(error).strip().splitlines()[-1][:200]) from None
    # A library of another problem would load too: its sizes must be this one's.
    expected = {"x": nlp["x"].numel(), "p": nlp["p"].numel() if "p" in nlp else 0, "g": nlp["g"].numel()}
    found = {"x": solver.size1_in("x0"), "p": solver.size1_in("p"), "g": solver.size1_out("g")}
    if found != expected:
        raise CompileError(f"its sizes {found} are not the problem's {expected}")
    return solver


def _compile(name: str, nlp: dict[str, casadi.MX], options: dict[str, Any], path: Path) -> None:
    """Generate and compile the library into ``path`` (written whole or not at all)."""
    cc = compiler()
    if cc is None:
        raise CompileError("no C compiler found (install gcc, or set CC)")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        work = Path(tempfile.mkdtemp(prefix="build-", dir=path.parent))
    except OSError as error:
        raise CompileError(f"the cache folder {path.parent} is not writable ({error.strerror})") from None
    try:
        source = work / f"{name}.c"
        # Not expanded: the MX graph keeps a mapped function a loop in C (expanded, its N copies take
        # minutes to compile).
        generator = casadi.nlpsol(name, "ipopt", nlp, options)
        # What generate_dependencies writes (the oracle and the functions IPOPT calls), into our folder
        # rather than the working directory.
        code = casadi.CodeGenerator(source.name, {"with_header": False})
        code.add(generator.oracle())
        for dependency in generator.get_function():
            code.add(generator.get_function(dependency))
        code.generate(f"{work}{os.sep}")
        built = work / path.name
        try:
            result = subprocess.run(
                [cc, *COMPILE_FLAGS, str(source), "-o", str(built)],
                capture_output=True,
                text=True,
                timeout=COMPILE_TIMEOUT,
            )
        except (OSError, subprocess.TimeoutExpired) as error:
            raise CompileError(f"the C compiler {cc} did not run ({error})") from None
        if result.returncode != 0:
            raise CompileError(f"the C compiler {cc} failed: {result.stderr.strip()[-300:]}")
        os.replace(built, path)  # atomic: a process that loads it meanwhile sees the old file or none
    except OSError as error:
        raise CompileError(f"the cache folder {path.parent} is not writable ({error.strerror})") from None
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _say(message: str) -> None:
    """Warn once per message and process."""
    if message not in _SAID:
        _SAID.add(message)
        warnings.warn(message, RuntimeWarning, stacklevel=3)
