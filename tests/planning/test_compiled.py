"""The planner's compiled NLP: the same plans as CasADi's own evaluation, cached, and every way it can
be missing falling back to that evaluation with one clear message."""

import dataclasses
import warnings

import numpy as np
import pytest

from puma_gym.models import keyframes
from puma_gym.planning import compiled
from puma_gym.planning.point_to_point import PointToPointOptions, PointToPointPlanner
from puma_gym.robot import Puma

pytestmark = pytest.mark.heavy  # compiles C code (seconds)

HOME, READY = (np.array(keyframes()[name]) for name in ("home", "ready"))
# A small problem: its library compiles in about a second.
OPTIONS = PointToPointOptions(intervals=20, velocity_limits=False, torque_margin=1.0, friction_scale=1.0)


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("PUMA_GYM_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("PUMA_GYM_COMPILE", raising=False)
    for memory in ("_SAID", "_FAILED"):
        monkeypatch.setattr(compiled, memory, set())
    # Unoptimised C compiles several times faster; what these tests check (the cache, the keys, the
    # fallbacks, the numbers) does not depend on it.
    monkeypatch.setattr(compiled, "COMPILE_FLAGS", ("-fPIC", "-shared", "-O0"))
    return tmp_path / "cache"


def plan(options=OPTIONS):
    """Build the planner and solve home -> ready; (result, the warnings it raised)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = PointToPointPlanner(Puma(), options).solve(HOME, READY)
    return result, [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)]


def libraries(cache):
    return sorted((cache / "casadi").glob("*.so"))


def test_the_compiled_nlp_plans_what_casadi_evaluates(cache, monkeypatch):
    fast, said = plan()
    assert said == [] and len(libraries(cache)) == 1
    monkeypatch.setenv("PUMA_GYM_COMPILE", "0")
    reference, said = plan()
    assert said == []  # turned off on purpose: nothing to say
    assert fast.success and reference.success
    # The same NLP evaluated by other code: equal up to rounding, which IPOPT's iterations carry to
    # about 1e-8 of the duration (far inside the solver's own tolerance, 1e-6).
    assert fast.duration == pytest.approx(reference.duration, rel=1e-7)
    # The motions may differ where the optimum is not unique (the wrist, by 2e-5 rad here, is not
    # what limits the time): each is a plan of the same problem, its torques within the limits.
    limits = Puma().torque_limits
    for result in (fast, reference):
        assert np.all(np.abs(result.tau) <= limits * (1 + 1e-6))
        np.testing.assert_array_equal(result.q[[0, -1]], [HOME, READY])


def test_fatrop_has_its_own_library_and_plans_what_casadi_evaluates(cache, monkeypatch):
    fatrop = dataclasses.replace(OPTIONS, solver="fatrop")
    ipopt, _ = plan()
    fast, said = plan(fatrop)
    assert said == [] and len(libraries(cache)) == 2  # the solver is in the key
    monkeypatch.setenv("PUMA_GYM_COMPILE", "0")
    reference, said = plan(fatrop)
    assert said == [] and fast.success and reference.success
    assert fast.duration == pytest.approx(reference.duration, rel=1e-7)
    assert fast.duration == pytest.approx(ipopt.duration, rel=1e-3)  # tests/planning/test_fatrop.py's bound


def test_the_planner_reports_its_last_solves_statistics(cache):
    planner = PointToPointPlanner(Puma(), OPTIONS)
    result = planner.solve(HOME, READY)
    stats = planner.solver_stats()
    assert stats["iter_count"] == result.iterations and stats["return_status"] == "Solve_Succeeded"
    functions = sum(v for k, v in stats.items() if k.startswith("t_wall_nlp"))
    assert 0 < functions < result.solve_time  # the NLP's functions are part of the solve's wall time


def test_a_second_planner_loads_the_cached_library_without_compiling(cache, monkeypatch):
    first, _ = plan()
    (library,) = libraries(cache)
    stamp = library.stat().st_mtime_ns

    def no_compiler(*args):
        raise AssertionError("compiled again")

    monkeypatch.setattr(compiled, "_compile", no_compiler)
    second, said = plan()
    assert said == [] and library.stat().st_mtime_ns == stamp
    assert second.duration == first.duration


def test_a_changed_problem_gets_its_own_library(cache):
    plan()
    PointToPointPlanner(Puma(), PointToPointOptions(intervals=21, velocity_limits=False))
    assert len(libraries(cache)) == 2


def test_no_compiler_falls_back_with_one_message(cache, monkeypatch):
    monkeypatch.setenv("CC", "no-such-compiler-here")
    result, said = plan()
    again, said_again = plan()
    assert result.success and again.duration == result.duration  # the same code twice: bit for bit
    assert len(said) == 1 and "no C compiler found" in said[0] and "virtual machine" in said[0]
    assert said_again == []  # said once per process
    assert not (cache / "casadi").exists() or libraries(cache) == []


def test_an_unwritable_cache_folder_falls_back_with_one_message(tmp_path, cache, monkeypatch):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("PUMA_GYM_CACHE_DIR", str(blocker / "cache"))  # a folder inside a file: cannot exist
    result, said = plan()
    assert result.success
    assert len(said) == 1 and "is not writable" in said[0] and str(blocker) in said[0]


def test_a_corrupt_cache_file_is_rebuilt(cache):
    reference, _ = plan()
    (library,) = libraries(cache)
    library.write_bytes(b"\x7fELF truncated")
    result, said = plan()
    assert len(said) == 1 and "does not load" in said[0] and "rebuilding" in said[0]
    assert result.duration == pytest.approx(reference.duration, rel=1e-12)
    assert library.stat().st_size > 10_000  # the rebuilt library


def test_a_corrupt_file_that_cannot_be_rebuilt_falls_back(cache, monkeypatch):
    reference, _ = plan()
    (library,) = libraries(cache)
    library.write_bytes(b"garbage")
    monkeypatch.setenv("CC", "no-such-compiler-here")
    result, said = plan()
    assert len(said) == 2 and "rebuilding" in said[0] and "no C compiler found" in said[1]
    assert result.duration == pytest.approx(reference.duration, rel=1e-7)


def test_a_failing_compile_falls_back_and_is_not_retried(cache, tmp_path, monkeypatch):
    failing, calls = tmp_path / "cc", tmp_path / "calls"
    failing.write_text(f"#!/bin/sh\necho run >> {calls}\necho 'cc: internal error' >&2\nexit 1\n")
    failing.chmod(0o755)
    monkeypatch.setenv("CC", str(failing))
    result, said = plan()
    again, _ = plan()
    assert result.success and again.duration == result.duration
    assert len(said) == 1 and "failed: cc: internal error" in said[0]
    assert calls.read_text() == "run\n"  # the second planner of the key went straight to the fallback
    # No half-built library, no build folder left behind (the lock file stays, empty).
    assert [p.name for p in (cache / "casadi").iterdir() if p.suffix != ".lock"] == []


def test_a_compiler_command_with_arguments_is_run_as_one(cache, tmp_path, monkeypatch):
    wrapper = tmp_path / "wrapping-cc"
    wrapper.write_text('#!/bin/sh\nshift\nexec cc "$@"\n')  # drops its first argument, then compiles
    wrapper.chmod(0o755)
    monkeypatch.setenv("CC", f"{wrapper} --dropped")
    result, said = plan()
    assert result.success and said == [] and len(libraries(cache)) == 1


def test_the_key_holds_the_formulas_themselves(cache):
    import dataclasses

    plan()
    params = Puma().params
    heavier = Puma.from_parameters(dataclasses.replace(params, mass=tuple(1.01 * m for m in params.mass)))
    PointToPointPlanner(heavier, OPTIONS)  # another robot: other numbers in the expressions, another file
    assert len(libraries(cache)) == 2


def test_a_compiled_function_evaluates_what_casadi_does_and_falls_back_with_one_message(cache, monkeypatch):
    """compiled_function (the MPC's model): the cached library gives CasADi's numbers; a compiler that
    fails gives CasADi's own function back, with one warning."""
    import casadi

    x = casadi.SX.sym("x", 3)
    function = casadi.Function("squares_and_sines", [x], [casadi.vertcat(x[0] ** 2, casadi.sin(x[1]) * x[2])])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fast = compiled.compiled_function(function, {"test": 1})
    assert [w for w in caught if issubclass(w.category, RuntimeWarning)] == []
    assert len(libraries(cache)) == 1 and fast is not function
    value = np.array([0.3, -1.2, 2.5])
    np.testing.assert_allclose(np.array(fast(value)).ravel(), np.array(function(value)).ravel(), rtol=1e-15)
    monkeypatch.setenv("CC", "false")  # a compiler that always fails, for another key
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        slow = compiled.compiled_function(function, {"test": 2})
    assert slow is function
    said = [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)]
    assert len(said) == 1 and "false failed" in said[0] and said[0].endswith("virtual machine instead (slower)")
