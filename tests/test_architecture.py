"""The package's imports: no circle anywhere, no module importing a higher layer, and the core
importing nothing of the rl extra (docs/architecture.md).

Read from the source with ``ast`` (every import, at module level or inside a function), so the
test sees what the code says, not what happened to be imported first.
"""

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "puma_gym"
RL = PACKAGE / "rl"

# Data flows one way, low to high: a module may import its own layer and the ones below.
LAYERS = [
    ["validation", "config", "workers"],
    ["models"],
    ["parameters", "formulas", "robot", "symbolic", "robot_report"],
    ["trajectories"],
    ["controllers"],
    ["planning"],
    ["registration", "tasks"],
    ["envs", "vector"],
    ["baselines"],
    ["rl"],  # the rl extra: it builds on the core, and the core never imports it (below)
    ["rollout", "video", "evaluation", "compare", "sweep", "evaluate"],
    ["cli"],
]
LAYER = {name: level for level, names in enumerate(LAYERS) for name in names}


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports_of(path: Path) -> set[str]:
    """The puma_gym modules ``path`` imports: ``from puma_gym.x import y`` is puma_gym.x.y when y is a
    module, else puma_gym.x."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names if alias.name.startswith("puma_gym")}
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("puma_gym"):
            for alias in node.names:
                candidate = f"{node.module}.{alias.name}"
                path = PACKAGE.parent / candidate.replace(".", "/")
                if path.with_suffix(".py").is_file() or (path / "__init__.py").is_file():
                    found.add(candidate)  # a submodule: `from puma_gym import formulas`
                else:
                    found.add(node.module)  # a name defined in (or handed on by) the module
    return found


@pytest.fixture(scope="module")
def graph():
    modules = {module_name(path): path for path in PACKAGE.rglob("*.py")}
    return {name: {m for m in imports_of(path) if m in modules and m != name} for name, path in modules.items()}


def test_no_import_circle(graph):
    # Tarjan's strongly connected components: any of more than one module is a circle.
    index, low, stack, on_stack, circles = {}, {}, [], set(), []

    def visit(node):
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for child in graph[node]:
            if child not in index:
                visit(child)
                low[node] = min(low[node], low[child])
            elif child in on_stack:
                low[node] = min(low[node], index[child])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                circles.append(sorted(component))

    for node in graph:
        if node not in index:
            visit(node)
    assert circles == []


def layer_of(module: str) -> int | None:
    parts = module.split(".")
    return LAYER.get(parts[1]) if len(parts) > 1 else None


def test_every_module_has_a_layer(graph):
    assert [m for m in graph if m != "puma_gym" and layer_of(m) is None] == []


def test_no_module_imports_a_higher_layer(graph):
    upward = [
        (module, imported)
        for module, imported_modules in graph.items()
        if module != "puma_gym"  # the package's face registers the ids and hands names on
        for imported in imported_modules
        if layer_of(imported) is not None and layer_of(imported) > layer_of(module)
    ]
    assert upward == []


def core_files() -> list[Path]:
    """The core's source: everything of puma_gym but the rl extra."""
    return sorted(path for path in PACKAGE.rglob("*.py") if RL not in path.parents)


def imported_names(path: Path) -> set[str]:
    """Every module ``path`` imports, of any package, anywhere in the file (``from a.b import c``
    gives a.b and a.b.c: c may be a module)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found |= {node.module} | {f"{node.module}.{alias.name}" for alias in node.names}
    return found


def test_the_core_imports_nothing_of_the_rl_extra():
    imports = {
        (str(path.relative_to(PACKAGE.parent)), name)
        for path in core_files()
        for name in imported_names(path)
        if name == "puma_gym.rl" or name.startswith("puma_gym.rl.")
    }
    assert imports == set()
    # and the check sees such an import where there is one
    assert any(name.startswith("puma_gym.rl.") for name in imported_names(RL / "__init__.py"))


def test_nothing_in_the_package_imports_the_studies_or_the_benchmarks():
    imports = {
        (str(path.relative_to(PACKAGE.parent)), name)
        for path in PACKAGE.rglob("*.py")
        for name in imported_names(path)
        if name.split(".")[0] in ("studies", "benchmarks")
    }
    assert imports == set()


LAZY = re.compile(r"(puma_gym\.rl(?:\.[A-Za-z_]\w*)*):([A-Za-z_]\w*)")


def defined_names(path: Path) -> set[str]:
    """The functions and classes defined at ``path``'s top level."""
    tree = ast.parse(path.read_text())
    return {node.name for node in tree.body if isinstance(node, (ast.FunctionDef, ast.ClassDef))}


def test_every_lazy_entry_into_the_rl_extra_names_a_function_that_exists():
    # How the core reaches the extra: "puma_gym.rl.module:function" strings, imported on use.
    entries = {
        match.groups()
        for path in core_files()
        for node in ast.walk(ast.parse(path.read_text()))
        if isinstance(node, ast.Constant) and isinstance(node.value, str)
        for match in [LAZY.fullmatch(node.value)]
        if match
    }
    assert ("puma_gym.rl.registry", "build_bundled") in entries  # the learned policies' builder
    missing = []
    for module, name in sorted(entries):
        path = PACKAGE.parent / module.replace(".", "/")
        source = path.with_suffix(".py") if path.with_suffix(".py").is_file() else path / "__init__.py"
        if not source.is_file() or name not in defined_names(source):
            missing.append(f"{module}:{name}")
    assert missing == []


@pytest.mark.parametrize(
    ("statement", "forbidden"),
    [
        ("from puma_gym.baselines import make_policy", ("casadi", "scipy", "torch", "puma_gym.rl")),
        ("import puma_gym.rl", ("torch", "stable_baselines3")),
        ("import puma_gym", ("casadi", "scipy", "torch", "stable_baselines3")),
        ("import gymnasium as gym, puma_gym; gym.make('PumaCircle-v0')", ("casadi", "torch")),
    ],
)
def test_light_imports_stay_light(statement, forbidden):
    code = f"import sys; {statement}; print(sorted(m for m in {forbidden!r} if m in sys.modules))"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "[]"


def code_windows(path: Path, width: int = 3) -> set[tuple[str, ...]]:
    """Every run of ``width`` consecutive code lines of ``path``, whitespace-normalised, without
    blank lines, comments and docstrings (the statements that carry logic)."""
    source = path.read_text()
    docstrings = set()
    for node in ast.walk(ast.parse(source)):
        body = getattr(node, "body", None)
        if (
            isinstance(body, list)
            and body
            and isinstance(body[0], ast.Expr)
            and isinstance(body[0].value, ast.Constant)
        ):
            docstrings |= set(range(body[0].lineno, body[0].end_lineno + 1))
    lines = [
        " ".join(line.split("#")[0].split())
        for number, line in enumerate(source.splitlines(), start=1)
        if number not in docstrings
    ]
    chunks: list[list[str]] = [[]]  # one per function: a window never spans two
    for line in lines:
        if line.startswith(("def ", "@", "class ")):  # signatures are not logic
            chunks.append([])
        elif line:
            chunks[-1].append(line)
    return {tuple(chunk[k : k + width]) for chunk in chunks for k in range(len(chunk) - width + 1)}


def test_the_single_and_the_batched_env_repeat_no_step_logic():
    """What the step does after the physics is written once (tasks.measurement, tasks.objectives):
    no three consecutive lines of the single env reappear in the batched one."""
    single, batched = PACKAGE / "envs" / "env.py", PACKAGE / "envs" / "vector_env.py"
    shared = code_windows(single) & code_windows(batched)
    assert shared == set(), sorted(shared)
    # and the check sees a repeat when there is one
    assert code_windows(single) & code_windows(single)


def test_the_batched_env_builds_no_single_env_and_both_are_configured_alike():
    """PumaVectorEnv imports nothing of PumaEnv's module; both envs hold an ArmConfig of the same settings."""
    import ast

    from puma_gym.envs import PumaEnv, PumaVectorEnv
    from puma_gym.envs.arm_config import ArmConfig

    tree = ast.parse((PACKAGE / "envs" / "vector_env.py").read_text())
    imported = {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)}
    assert "puma_gym.envs.env" not in imported
    single, batched = PumaEnv("circle", friction_scale=0.5), PumaVectorEnv(2, "circle", friction_scale=0.5)
    assert isinstance(single.config, ArmConfig) and isinstance(batched.config, ArmConfig)
    assert single.config.settings == batched.config.settings
    assert not any(isinstance(value, PumaEnv) for value in vars(batched).values())
    single.close(), batched.close()


def test_baselines_hands_on_no_planner_name():
    # The planners are imported from puma_gym.planning; the baselines package re-exports none of them.
    import puma_gym.baselines as baselines
    import puma_gym.planning as planning

    assert not hasattr(baselines, "__getattr__")
    assert [name for name in planning.__all__ if hasattr(baselines, name)] == []


CORE_WITHOUT_RL = """
import sys, tempfile
sys.modules["stable_baselines3"] = None  # as if neither were installed: importing either fails
sys.modules["torch"] = None
import gymnasium as gym
import puma_gym, puma_gym.baselines, puma_gym.compare
from puma_gym.baselines import POLICIES, make_policy
from puma_gym.compare import CompareConfig, default_policies, report
env = gym.make("PumaCircle-v0")
observation, _ = env.reset(seed=0)
print(make_policy("osc", env).predict(observation, deterministic=True)[0].shape)
print([name for name in POLICIES if name not in default_policies()])
with tempfile.TemporaryDirectory() as out:
    tasks = ["PumaCircle-v0", "PumaReachMinTime-v0"]
    config = CompareConfig(tasks=tasks, conditions=["nominal"], seeds=[0], max_steps=20, out=out, plots=False, jobs=1)
    print(report(config).splitlines()[-1])
print(sorted(name for name in sys.modules if name.startswith("puma_gym.rl")))
"""


@pytest.mark.heavy
def test_the_core_runs_a_policy_and_a_short_compare_without_torch_and_stable_baselines3():
    result = subprocess.run([sys.executable, "-c", CORE_WITHOUT_RL], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-3000:]
    shape, left_out, note, rl_modules = result.stdout.strip().splitlines()[-4:]
    assert shape == "(3,)"
    assert left_out == "['residual_sac', 'residual_sac_osc', 'residual_sac_plan']"
    learned = "residual_sac, residual_sac_osc, residual_sac_plan"
    assert note == f'left out {learned}: the rl extra is not installed (pip install -e ".[rl]")'
    assert rl_modules == "[]"  # the core never reached into the extra
