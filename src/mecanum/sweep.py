"""Parameter sweeps: a sweep file, its rollouts, chunks run anywhere, resumable results.

A sweep file (TOML, docs/sweeps.md) names a base configuration and what to vary:

``[sweep]``
    ``base`` (a config TOML, relative to the sweep file), ``count`` (random samples),
    ``chunk_size``, ``worst`` (rollouts drawn), ``trajectories`` and ``scenarios`` (lists;
    a scenario is a ``scenario.name`` or a named table of ``perturb.*`` values).
``[base]``
    inline configuration tables laid over ``base`` (``[base.network]`` ...).
``[grid]``
    ``"section.field" = [values]`` or ``{linspace|logspace = [lo, hi, n]}`` or
    ``{range = [start, stop]}``: the cartesian product of all axes.
``[random]``
    ``"section.field" = {dist = "uniform"|"normal"|"loguniform"|"integers", ..., seed = N}``:
    ``count`` seeded draws, sample j of every distribution going together.

Parameters are configuration fields (``network.learning_rate``) or perturbations of the
rollout's world (``perturb.offset_x``, ``perturb.noise_xy``, ``perturb.radius_error_left``,
...; :data:`PERTURB_FIELDS`). Rollouts = trajectories x scenarios x grid x samples, numbered
in that order. Rollouts that share every structural setting run together in the batch
simulator (:mod:`mecanum.batch`); others (a physics plant, another controller) run one by one
in the single loop. Chunks of rollouts are pure functions of the resolved sweep, so they run
in this process, in local worker processes or on a Dask cluster alike, and each finished
chunk's rows are written atomically: a resumed sweep runs exactly the chunks not on disk.
"""

from __future__ import annotations

import csv
import dataclasses
import difflib
import itertools
import json
import math
import os
from pathlib import Path

import numpy as np

from .batch import PER_ROLLOUT_FIELDS, Perturbation, batchable, rollout_arrays, single_rollout
from .config import SCENARIO_NAMES, ConfigError, config_from_dict, iter_fields, read_toml, to_dict, validate_value

__all__ = ["Sweep", "load_sweep", "sweep_from_dict", "plan", "materialize", "plan_chunks", "run_chunk", "run_sweep",
           "PERTURB_FIELDS",
           "SCENARIOS", "read_results", "MAX_ROLLOUTS"]

#: Sweep-only parameters: the rollout's world, not its configuration. name -> (unit, lo, hi, description).
PERTURB_FIELDS = {
    "offset_x": ("m", -100.0, 100.0, "added to the start pose's x"),
    "offset_y": ("m", -100.0, 100.0, "added to the start pose's y"),
    "offset_phi": ("rad", -10.0, 10.0, "added to the start pose's heading"),
    "noise_xy": ("m", 0.0, 10.0, "standard deviation of the measured x and y"),
    "noise_phi": ("rad", 0.0, 10.0, "standard deviation of the measured heading"),
    "radius_error": ("-", -0.5, 0.5, "relative error of every true wheel radius (0.03 = +3 %)"),
    "radius_error_left": ("-", -0.5, 0.5, "added to the relative radius error of both left wheels"),
    "radius_error_right": ("-", -0.5, 0.5, "added to the relative radius error of both right wheels"),
    "radius_error_fl": ("-", -0.5, 0.5, "added to the front-left wheel's relative radius error"),
    "radius_error_fr": ("-", -0.5, 0.5, "added to the front-right wheel's relative radius error"),
    "radius_error_rl": ("-", -0.5, 0.5, "added to the rear-left wheel's relative radius error"),
    "radius_error_rr": ("-", -0.5, 0.5, "added to the rear-right wheel's relative radius error"),
}

#: Named scenarios: the benchmark's (``scenario.name``, docs/bench.md#scenarios); the batch models
#: nominal, offset, noise and wheel_mismatch, the others run rollout by rollout in the single loop.
SCENARIOS = SCENARIO_NAMES

#: Refuse sweeps of more rollouts than this (a memory and time guard, docs/decisions.md#sweep-size).
MAX_ROLLOUTS = 200_000
#: Seconds to wait for a Dask scheduler (``--dask``) before giving up; nothing is written before.
DASK_CONNECT_TIMEOUT = 5
_NAME_CHARS = frozenset("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_.-")

_SWEEP_KEYS = {"base", "name", "count", "chunk_size", "worst", "trajectories", "scenarios"}
_DISTS = {"uniform": ("low", "high"), "normal": ("mean", "std"), "loguniform": ("low", "high"),
          "integers": ("low", "high")}
_FIELDS = {f"{sec}.{name}": spec for sec, name, _d, spec in iter_fields()}
_METRIC_KEYS = [
    "steps", "duration_s",
    *[f"{s}_{ax}_{u}" for ax, u in (("ex", "m"), ("ey", "m"), ("ephi", "rad")) for s in ("max_abs", "rms", "mean", "iae")],
    "max_position_error_m", "rms_position_error_m", "control_effort_rad", "max_abs_wheel_speed_radps",
    "max_abs_dvx_mps", "max_abs_dvy_mps", "max_abs_domega_radps", "max_abs_wheel_speed_error_radps",
    "final_cost", "max_cost", "guard_events", "pose_faults",
]


def _close(name: str, valid) -> str:
    m = difflib.get_close_matches(str(name), list(valid), n=1, cutoff=0.5)
    return f"; did you mean '{m[0]}'?" if m else ""


def _param_names():
    return list(_FIELDS) + [f"perturb.{k}" for k in PERTURB_FIELDS]


def _check_param(where: str, name) -> str:
    if not isinstance(name, str) or name not in _FIELDS and not (
            name.startswith("perturb.") and name[8:] in PERTURB_FIELDS):
        raise ConfigError(f"{where}.{name}: unknown parameter{_close(name, _param_names())} "
                          "(parameters are config fields 'section.field' or perturb.*; docs/sweeps.md)")
    return name


def _check_value(where: str, name: str, value):
    """Validate one value of parameter ``name``; return it normalised."""
    if name.startswith("perturb."):
        unit, lo, hi, _ = PERTURB_FIELDS[name[8:]]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ConfigError(f"{where}: must be a finite number (got {value!r})")
        if not lo <= value <= hi:
            u = f" {unit}" if unit != "-" else ""
            raise ConfigError(f"{where}: must be in [{lo:g}, {hi:g}]{u} (got {value!r})")
        return float(value)
    spec = _FIELDS[name]
    if spec.kind == "floats3" and isinstance(value, (int, float)) and not isinstance(value, bool):
        value = [value, value, value]  # a number for a 3-vector field sets all three
    return validate_value(where, value, spec)


def _grid_values(where: str, name: str, spec) -> list:
    if isinstance(spec, list):
        vals = spec
    elif isinstance(spec, dict):
        if len(spec) != 1 or next(iter(spec)) not in ("linspace", "logspace", "range"):
            raise ConfigError(f"{where}: a grid is a list of values or one of {{linspace = [lo, hi, n]}}, "
                              f"{{logspace = [lo, hi, n]}}, {{range = [start, stop]}} (got keys {sorted(spec)})")
        kind, arg = next(iter(spec.items()))
        if kind == "range":
            if not (isinstance(arg, list) and len(arg) in (2, 3) and all(type(v) is int for v in arg)):
                raise ConfigError(f"{where}.range: must be [start, stop] or [start, stop, step] integers (got {arg!r})")
            if len(arg) == 3 and arg[2] == 0:
                raise ConfigError(f"{where}.range: step must not be 0")
            if len(range(*arg)) > MAX_ROLLOUTS:
                raise ConfigError(f"{where}.range: {len(range(*arg))} values is more than a sweep's "
                                  f"{MAX_ROLLOUTS} rollouts (docs/decisions.md#sweep-size)")
            vals = list(range(*arg))
        else:
            if not (isinstance(arg, list) and len(arg) == 3 and all(
                    isinstance(v, (int, float)) and not isinstance(v, bool) for v in arg)):
                raise ConfigError(f"{where}.{kind}: must be [lo, hi, n] (got {arg!r})")
            lo, hi, n = arg
            if not float(n).is_integer() or n < 0:
                raise ConfigError(f"{where}.{kind}: n must be a whole number >= 1 (got {n!r})")
            n = int(n)
            if n > MAX_ROLLOUTS:
                raise ConfigError(f"{where}.{kind}: n = {n} is more than a sweep's {MAX_ROLLOUTS} rollouts "
                                  "(docs/decisions.md#sweep-size)")
            if kind == "logspace" and not (lo > 0 and hi > 0):
                raise ConfigError(f"{where}.logspace: lo and hi must be > 0 (got {lo!r}, {hi!r})")
            vals = (np.linspace(lo, hi, n) if kind == "linspace" else np.geomspace(lo, hi, n)).tolist()
    else:
        raise ConfigError(f"{where}: must be a list of values or a table like {{linspace = [lo, hi, n]}} "
                          f"(got {type(spec).__name__} {spec!r})")
    if not vals:
        raise ConfigError(f"{where}: empty grid (give at least one value)")
    return [_check_value(f"{where}[{i}]", name, v) for i, v in enumerate(vals)]


def _draw(where: str, name: str, spec, count: int) -> tuple[dict, list]:
    if not isinstance(spec, dict):
        raise ConfigError(f"{where}: must be a table {{dist = \"uniform\", low = .., high = .., seed = ..}} "
                          f"(got {spec!r})")
    dist = spec.get("dist")
    if dist not in _DISTS:
        raise ConfigError(f"{where}.dist: must be one of {', '.join(_DISTS)} (got {dist!r}){_close(dist, _DISTS)}")
    need = _DISTS[dist]
    for key in spec:
        if key not in ("dist", "seed", *need):
            raise ConfigError(f"{where}.{key}: unknown key for dist = \"{dist}\" (takes {', '.join(need)}, seed)"
                              f"{_close(key, need + ('seed',))}")
    if "seed" not in spec:
        raise ConfigError(f"{where}: a distribution needs a seed (add seed = <integer>) so the sweep is reproducible")
    seed = spec["seed"]
    if type(seed) is not int or seed < 0:
        raise ConfigError(f"{where}.seed: must be an integer >= 0 (got {seed!r})")
    for key in need:
        v = spec.get(key)
        if v is None:
            raise ConfigError(f"{where}.{key}: missing (dist = \"{dist}\" takes {', '.join(need)})")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ConfigError(f"{where}.{key}: must be a finite number (got {v!r})")
    a, b = (spec[k] for k in need)
    rng = np.random.default_rng(seed)
    if dist == "uniform":
        if not a < b:
            raise ConfigError(f"{where}: needs low < high (got {a!r}, {b!r})")
        vals = rng.uniform(a, b, count).tolist()
    elif dist == "normal":
        if not b >= 0:
            raise ConfigError(f"{where}.std: must be >= 0 (got {b!r})")
        vals = rng.normal(a, b, count).tolist()
    elif dist == "loguniform":
        if not 0 < a < b:
            raise ConfigError(f"{where}: needs 0 < low < high (got {a!r}, {b!r})")
        vals = np.exp(rng.uniform(math.log(a), math.log(b), count)).tolist()
    else:
        if type(a) is not int or type(b) is not int or a > b:
            raise ConfigError(f"{where}: integers needs whole numbers low <= high (got {a!r}, {b!r})")
        vals = rng.integers(a, b, count, endpoint=True).tolist()
    out = [_check_value(f"{where} (draw {i})", name, v) for i, v in enumerate(vals)]
    return dict(spec), out


@dataclasses.dataclass
class Sweep:
    """A validated sweep: the resolved base config dict and the axes, with every value expanded."""

    base: dict
    name: str
    count: int
    chunk_size: int
    worst: int
    trajectories: list  # [(label, {trajectory field: value})] or [None]
    scenarios: list  # [(label, {perturb field: value})] or [None]
    grid: dict  # param -> list of values
    random: dict  # param -> (spec dict, list of count values)

    @property
    def params(self) -> list[str]:
        """The varied parameters (columns of the results), in rollout order."""
        out = []
        if self.trajectories != [None]:
            out.append("trajectory")
        if self.scenarios != [None]:
            out.append("scenario")
        return out + list(self.grid) + list(self.random)

    def __len__(self) -> int:
        n = len(self.trajectories) * len(self.scenarios) * self.count
        for v in self.grid.values():
            n *= len(v)
        return n

    def rollouts(self):
        """Yield (index, {param: value}, sample) for every rollout, in order (trajectory, scenario, grid, sample)."""
        axes = [list(enumerate(self.trajectories)), list(enumerate(self.scenarios))] + [
            list(enumerate(v)) for v in self.grid.values()]
        names = list(self.grid)
        i = 0
        for combo in itertools.product(*axes):
            (_, traj), (_, scen), *gvals = combo
            for j in range(self.count):
                p = {}
                if traj is not None:
                    p["trajectory"] = traj[0]
                if scen is not None:
                    p["scenario"] = scen[0]
                for name, (_, v) in zip(names, gvals):
                    p[name] = v
                for name, (_, vals) in self.random.items():
                    p[name] = vals[j]
                yield i, p, j
                i += 1

    def rollout(self, i: int) -> tuple[dict, int]:
        """(params, random-sample index) of rollout ``i``, as :meth:`rollouts` yields them, decoded from
        the index (trajectory, scenario, grid axes, sample: a mixed-radix number), without the others."""
        radices = [len(self.trajectories), len(self.scenarios), *[len(v) for v in self.grid.values()], self.count]
        if not 0 <= i < math.prod(radices):
            raise IndexError(f"rollout {i} is not in this sweep of {len(self)}")
        digits = []
        for n in reversed(radices):
            i, d = divmod(i, n)
            digits.append(d)
        t, s, *g, j = reversed(digits)
        p = {}
        if self.trajectories[t] is not None:
            p["trajectory"] = self.trajectories[t][0]
        if self.scenarios[s] is not None:
            p["scenario"] = self.scenarios[s][0]
        for (name, vals), k in zip(self.grid.items(), g):
            p[name] = vals[k]
        for name, (_, vals) in self.random.items():
            p[name] = vals[j]
        return p, j

    def resolved_toml(self) -> str:
        """The sweep with every value expanded and the base configuration in full: reloadable."""
        lines = ["# Resolved mecanum sweep: every grid expanded, the base configuration in full.", "",
                 "[sweep]", f"name = {_tv(self.name)}", f"count = {self.count}", f"chunk_size = {self.chunk_size}",
                 f"worst = {self.worst}", f"# rollouts = {len(self)}"]
        if self.trajectories != [None]:
            lines.append("trajectories = [" + ", ".join(
                _tv({"name": lab, **body}) for lab, body in self.trajectories) + "]")
        if self.scenarios != [None]:
            lines.append("scenarios = [" + ", ".join(
                _tv(lab) if "scenario.name" in body else _tv({"name": lab, **{k[8:]: v for k, v in body.items()}})
                for lab, body in self.scenarios) + "]")
        lines += ["", "[grid]"] + [f"{_tv(k)} = {_tv(v)}" for k, v in self.grid.items()]
        lines += ["", "[random]"] + [f"{_tv(k)} = {_tv(spec)}" for k, (spec, _v) in self.random.items()]
        for sec, body in self.base.items():
            lines += ["", f"[base.{sec}]"]
            lines += [f"# {k} = (unset)" if v is None else f"{k} = {_tv(v)}" for k, v in body.items()]
        return "\n".join(lines) + "\n"


def _tv(v) -> str:
    """A TOML value (inline tables for dicts)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("nan" if v != v else ("inf" if v > 0 else "-inf"))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_tv(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_tv(k) if not k.isidentifier() else k} = {_tv(x)}" for k, x in v.items()
                                if x is not None) + " }"
    raise TypeError(type(v))


def _merge(into: dict, over: dict) -> dict:
    out = {k: dict(v) if isinstance(v, dict) else v for k, v in into.items()}
    for sec, body in over.items():
        if isinstance(body, dict) and isinstance(out.get(sec), dict):
            out[sec].update(body)
        else:
            out[sec] = body
    return out


def _count(name: str, value, lo: int) -> int:
    if isinstance(value, float) and value.is_integer():
        value = int(value)
    if type(value) is not int:
        raise ConfigError(f"sweep.{name}: must be a whole number (got {value!r})")
    if value < lo:
        raise ConfigError(f"sweep.{name}: must be >= {lo} (got {value})")
    return value


def _sweep_name(name) -> str:
    """``sweep.name`` checked: it names the default output folder ``sweeps/<name>``, so no path tricks."""
    if not isinstance(name, str):
        raise ConfigError(f"sweep.name: must be a string (got {name!r})")
    if not name or not set(name) <= _NAME_CHARS or ".." in name or name.startswith("."):
        raise ConfigError(f"sweep.name: must be letters, digits, '_', '.' and '-' only, not starting with '.' "
                          f"and without '..' (it names the folder sweeps/<name>) (got {name!r})")
    return name


def _check_size(count: int, trajectories: list, scenarios: list, grid: dict) -> None:
    """Refuse more than :data:`MAX_ROLLOUTS` rollouts (one line naming the factors)."""
    factors = [(f"{len(trajectories)} trajectories", len(trajectories)) if trajectories != [None] else None,
               (f"{len(scenarios)} scenarios", len(scenarios)) if scenarios != [None] else None,
               *[(f"{len(v)} {k}", len(v)) for k, v in grid.items()],
               (f"sweep.count {count}", count)]
    factors = [f for f in factors if f is not None]
    total = math.prod(n for _, n in factors)
    if total > MAX_ROLLOUTS:
        raise ConfigError(f"sweep: {total} rollouts ({' x '.join(t for t, _ in factors)}) exceed the limit of "
                          f"{MAX_ROLLOUTS}; split it into several sweeps (docs/decisions.md#sweep-size)")


def _trajectory_axis(items) -> list:
    if not isinstance(items, list) or not items:
        raise ConfigError("sweep.trajectories: must be a non-empty list of path names or trajectory tables")
    out, seen = [], set()
    for i, it in enumerate(items):
        where = f"sweep.trajectories[{i}]"
        if isinstance(it, str):
            label, body = it, {"path": it}
        elif isinstance(it, dict):
            body = dict(it)
            label = body.pop("name", None) or body.get("path") or f"trajectory{i}"
            for k in body:
                if f"trajectory.{k}" not in _FIELDS:
                    raise ConfigError(f"{where}.{k}: unknown trajectory field"
                                      f"{_close(k, [n[11:] for n in _FIELDS if n.startswith('trajectory.')])}")
            body = {k: validate_value(f"{where}.{k}", v, _FIELDS[f"trajectory.{k}"]) for k, v in body.items()}
        else:
            raise ConfigError(f"{where}: must be a path name or a table of trajectory fields (got {it!r})")
        if label in seen:
            raise ConfigError(f"{where}: the name {label!r} is used twice")
        seen.add(label)
        out.append((str(label), body))
    return out


def _scenario_axis(items) -> list:
    """[(label, overrides)]: a name sets ``scenario.name``; a table {name, perturb fields} sets perturbations."""
    if not isinstance(items, list) or not items:
        raise ConfigError("sweep.scenarios: must be a non-empty list of scenario names or tables")
    out, seen = [], set()
    for i, it in enumerate(items):
        where = f"sweep.scenarios[{i}]"
        if isinstance(it, str):
            if it not in SCENARIO_NAMES:
                raise ConfigError(f"{where}: unknown scenario {it!r}; valid: {', '.join(SCENARIO_NAMES)}"
                                  f"{_close(it, SCENARIO_NAMES)}")
            label, body = it, {"scenario.name": it}
        elif isinstance(it, dict):
            body = dict(it)
            label = body.pop("name", None)
            if not isinstance(label, str) or not label:
                raise ConfigError(f"{where}.name: a scenario table needs a name")
            for k in body:
                if k not in PERTURB_FIELDS:
                    raise ConfigError(f"{where}.{k}: unknown perturbation{_close(k, PERTURB_FIELDS)}; "
                                      f"valid: {', '.join(PERTURB_FIELDS)}")
            body = {f"perturb.{k}": _check_value(f"{where}.{k}", f"perturb.{k}", v) for k, v in body.items()}
        else:
            raise ConfigError(f"{where}: must be a scenario name or a table (got {it!r})")
        if label in seen:
            raise ConfigError(f"{where}: the name {label!r} is used twice")
        seen.add(label)
        out.append((label, body))
    return out


def sweep_from_dict(data: dict, base_dir: Path | None = None) -> Sweep:
    """Validate a parsed sweep file (nested dicts); relative ``sweep.base`` paths start at ``base_dir``."""
    from .config import load_config

    if not isinstance(data, dict):
        raise ConfigError("sweep file: must be a TOML document with a [sweep] table")
    for key in data:
        if key not in ("sweep", "base", "grid", "random"):
            raise ConfigError(f"{key}: unknown table in a sweep file{_close(key, ('sweep', 'base', 'grid', 'random'))}"
                              "; valid: sweep, base, grid, random")
    sw = data.get("sweep", {})
    if not isinstance(sw, dict):
        raise ConfigError("sweep: must be a table [sweep]")
    for key in sw:
        if key not in _SWEEP_KEYS:
            raise ConfigError(f"sweep.{key}: unknown key{_close(key, _SWEEP_KEYS)}; valid: {', '.join(sorted(_SWEEP_KEYS))}")
    base_cfg = {}
    if "base" in sw:
        if not isinstance(sw["base"], str):
            raise ConfigError(f"sweep.base: must be the path of a config TOML (got {sw['base']!r})")
        p = Path(sw["base"])
        if not p.is_absolute() and base_dir is not None:
            p = base_dir / p
        base_cfg = read_toml(p, "sweep.base")
        load_config(p)  # validated on its own first, so its errors name its own fields
    inline = data.get("base", {})
    if not isinstance(inline, dict):
        raise ConfigError("base: must be tables of configuration fields, e.g. [base.network]")
    base = to_dict(config_from_dict(_merge(base_cfg, inline)))
    grid_in = data.get("grid", {})
    rand_in = data.get("random", {})
    for tname, tab in (("grid", grid_in), ("random", rand_in)):
        if not isinstance(tab, dict):
            raise ConfigError(f"{tname}: must be a table [{tname}] of \"section.field\" = ...")
    has_random = bool(rand_in)
    if "count" in sw:
        count = _count("count", sw["count"], 1)
    elif has_random:
        raise ConfigError("sweep.count: [random] draws count samples; set sweep.count = <number of samples>")
    else:
        count = 1
    chunk_size = _count("chunk_size", sw.get("chunk_size", 256), 1)
    worst = _count("worst", sw.get("worst", 4), 0)
    name = _sweep_name(sw.get("name", "sweep"))
    if not (grid_in or rand_in or any(k in sw for k in ("count", "trajectories", "scenarios"))):
        what = "no [sweep] table, [grid] or [random]" if "sweep" not in data else "no [grid] or [random] axes"
        raise ConfigError(f"sweep: nothing to sweep ({what}); add [grid] or [random] parameters, or sweep.count, "
                          "sweep.trajectories or sweep.scenarios (docs/sweeps.md)")
    trajectories = _trajectory_axis(sw["trajectories"]) if "trajectories" in sw else [None]
    scenarios = _scenario_axis(sw["scenarios"]) if "scenarios" in sw else [None]
    grid = {}
    for key, spec in grid_in.items():
        _check_param("grid", key)
        grid[key] = _grid_values(f"grid.{key}", key, spec)
    _check_size(count, trajectories, scenarios, grid)  # before drawing count samples per [random] parameter
    rand = {}
    for key, spec in rand_in.items():
        _check_param("random", key)
        if key in grid:
            raise ConfigError(f"random.{key}: already swept in [grid]")
        rand[key] = _draw(f"random.{key}", key, spec, count)
    swept = set(grid) | set(rand)
    if trajectories != [None]:
        for lab, body in trajectories:
            for k in body:
                if f"trajectory.{k}" in swept:
                    raise ConfigError(f"grid.trajectory.{k}: also set by sweep.trajectories ({lab!r}); choose one")
    if scenarios != [None]:
        for lab, body in scenarios:
            for k in body:
                if k in swept:
                    raise ConfigError(f"{k}: set both by scenario {lab!r} and by [grid]/[random]; choose one")
    sweep = Sweep(base, name, count, chunk_size, worst, trajectories, scenarios, grid, rand)
    for key, vals in grid.items():  # cross-field checks (e.g. an unknown path) once per structural value
        if not key.startswith("perturb.") and key not in PER_ROLLOUT_FIELDS:
            for v in vals:
                config_from_dict(_merge(base, _nest({key: v})))
    for lab, body in (trajectories if trajectories != [None] else []):
        config_from_dict(_merge(base, {"trajectory": body}))
    return sweep


def load_sweep(path) -> Sweep:
    """Load and validate a sweep file (TOML); raises ConfigError naming the problem."""
    p = Path(path)
    data = read_toml(p, "SWEEP")
    return sweep_from_dict(data, p.parent)


def _nest(flat: dict) -> dict:
    out: dict = {}
    for key, v in flat.items():
        sec, _, name = key.partition(".")
        out.setdefault(sec, {})[name] = v
    return out


# ----------------------------------------------------------------------------------------
# Chunks: plain data in, plain rows out (picklable for processes and Dask).
# ----------------------------------------------------------------------------------------
def _split(sweep: Sweep, params: dict):
    """(structural overrides, per-rollout config overrides, perturbation fields) of one rollout."""
    struct, per, pert = {}, {}, {}
    if "trajectory" in params:
        lab = params["trajectory"]
        struct.update({f"trajectory.{k}": v for k, v in dict(sweep.trajectories)[lab].items()})
    if "scenario" in params:
        for key, v in dict(sweep.scenarios)[params["scenario"]].items():
            if key.startswith("perturb."):
                pert[key[8:]] = v
            else:
                struct[key] = v
    for key, v in params.items():
        if key in ("trajectory", "scenario"):
            continue
        if key.startswith("perturb."):
            pert[key[8:]] = v
        elif key in PER_ROLLOUT_FIELDS:
            per[key] = v
        else:
            struct[key] = v
    return struct, per, pert


def _structural(key: str) -> bool:
    return not key.startswith("perturb.") and key not in PER_ROLLOUT_FIELDS


def plan(sweep: Sweep) -> list[dict]:
    """The sweep's chunks as light descriptors ``{"id", "struct", "indices"}`` (rollout numbers, an
    ``array('q')``): what :func:`plan_chunks` returns, without each rollout's parameters, which
    :func:`materialize` builds when the chunk is run (docs/decisions.md#sweep-chunks).

    Groups are found per combination of the axes' structural contributions, not per rollout:
    every axis value maps to the structural fields it sets (``_split``'s first part), and the
    random samples are an axis only when a ``[random]`` parameter is structural.
    """
    from array import array

    def ids(contribs):  # canonical id per axis value: equal contributions share one (and so a group)
        seen: dict = {}
        return [seen.setdefault(json.dumps(c, sort_keys=True), len(seen)) for c in contribs], contribs

    axes = [ids([{} if t is None else {f"trajectory.{k}": v for k, v in t[1].items()} for t in sweep.trajectories]),
            ids([{} if c is None else {k: v for k, v in c[1].items() if not k.startswith("perturb.")}
                 for c in sweep.scenarios])]
    axes += [ids([{key: v} if _structural(key) else {} for v in vals]) for key, vals in sweep.grid.items()]
    rstruct = [k for k in sweep.random if _structural(k)]
    count = sweep.count
    if rstruct:  # samples differ in structure: the sample is an axis of its own, one rollout per combination
        axes.append(ids([{k: sweep.random[k][1][j] for k in rstruct} for j in range(count)]))
        span = 1
    else:
        span = count
    groups: dict = {}
    n = 0
    for combo in itertools.product(*[range(len(a[0])) for a in axes]):
        key = tuple(a[0][c] for a, c in zip(axes, combo))
        g = groups.get(key)
        if g is None:
            struct: dict = {}
            for a, c in zip(axes, combo):
                struct.update(a[1][c])
            g = groups[key] = (struct, array("q"))
        g[1].extend(range(n, n + span))
        n += span
    chunks = []
    cs = sweep.chunk_size
    for struct, idx in groups.values():  # in order of first appearance
        for s in range(0, len(idx), cs):
            chunks.append({"id": len(chunks), "struct": struct, "indices": idx[s: s + cs]})
    return chunks


def materialize(sweep: Sweep, chunk: dict) -> dict:
    """The runnable chunk of a :func:`plan` descriptor: ``{"id", "base", "struct", "rollouts": [[index,
    per, pert, sample]]}``, plain data (picklable for processes and Dask)."""
    rolls = []
    for i in chunk["indices"]:
        params, j = sweep.rollout(i)
        _struct, per, pert = _split(sweep, params)
        rolls.append([i, per, pert, j])
    return {"id": chunk["id"], "base": sweep.base, "struct": chunk["struct"], "rollouts": rolls}


def plan_chunks(sweep: Sweep) -> list[dict]:
    """The sweep's chunks, deterministic: rollouts grouped by structural settings, then cut to chunk_size.

    Each chunk is plain data: ``{"id", "base", "struct", "rollouts": [[index, per, pert, sample]]}``
    (docs/decisions.md#sweep-chunks). This builds every rollout's parameters; :func:`plan` and
    :func:`materialize` are the lazy pair the runner uses.
    """
    return [materialize(sweep, c) for c in plan(sweep)]


def _perturbation(pert: dict) -> Perturbation:
    g = pert.get
    common = g("radius_error", 0.0)
    left, right = g("radius_error_left", 0.0), g("radius_error_right", 0.0)
    radius = (common + left + g("radius_error_fl", 0.0), common + right + g("radius_error_fr", 0.0),
              common + left + g("radius_error_rl", 0.0), common + right + g("radius_error_rr", 0.0))
    nxy, nph = g("noise_xy", 0.0), g("noise_phi", 0.0)
    return Perturbation(offset=(g("offset_x", 0.0), g("offset_y", 0.0), g("offset_phi", 0.0)),
                        noise=(nxy, nph) if (nxy or nph) else None,
                        radius_error=tuple(float(v) for v in radius))


def _rollout_config(cfg, per: dict, sample: int):
    """The group config with one rollout's per-rollout fields (values validated at load).

    The noise seed is the base ``simulation.seed`` plus the random sample's index, unless
    ``simulation.seed`` is swept (docs/decisions.md#sweep-seeds).
    """
    changes: dict = {}
    for key, v in per.items():
        sec, _, name = key.partition(".")
        changes.setdefault(sec, {})[name] = v
    if "simulation.seed" not in per:
        changes.setdefault("simulation", {})["seed"] = cfg.simulation.seed + sample
    out = cfg
    for sec, body in changes.items():
        out = dataclasses.replace(out, **{sec: dataclasses.replace(getattr(out, sec), **body)})
    return out


def chunk_configs(chunk: dict):
    """(group config, [(index, rollout config, Perturbation)]) of a chunk."""
    group = config_from_dict(_merge(chunk["base"], _nest(chunk["struct"])))
    return group, [(i, _rollout_config(group, per, j), _perturbation(pert)) for i, per, pert, j in chunk["rollouts"]]


def run_chunk(chunk: dict, logs: bool = False, exact_exp: bool = False):
    """Run one chunk; return its rows (index, status, fail_step, message, metrics) in rollout order.

    Batchable groups (kinematic plant; nn, reference or feedforward) run in one
    :class:`~mecanum.batch.BatchSimulation`; others run rollout by rollout in the single loop.
    With ``logs`` also returns the per-rollout Results: (rows, results).
    """
    from .batch import BatchSimulation
    from .controllers.base import DivergenceError
    from .experiment import build_robot, build_trajectory
    from .metrics import tracking_metrics
    from .plants.base import PlantError
    from .simulate import PoseError

    group, items = chunk_configs(chunk)
    traj = build_trajectory(group)
    rows, results = [], []
    if batchable(group) is None:
        kw = rollout_arrays([c for _, c, _ in items], [p for _, _, p in items], traj, check=False)  # one group
        res = BatchSimulation(traj, build_robot(group), len(items), exact_exp=exact_exp, **kw).run(logs=logs)
        for (i, _c, _p), row, msg in zip(items, res.rows(), res.messages):
            rows.append({"rollout": i, "chunk": chunk["id"], "status": row.pop("status"),
                         "fail_step": row.pop("fail_step"), "message": msg or "", **row})
        results = res.results or []
    else:
        for i, c, p in items:
            try:
                r = single_rollout(c, p, traj)
                m = tracking_metrics(r, build_robot(c))  # the rollout's robot (its J), as the batch's rows
                rows.append({"rollout": i, "chunk": chunk["id"], "status": "ok", "fail_step": -1, "message": "", **m})
                results.append(r)
            except (DivergenceError, PoseError, PlantError) as exc:
                status = {DivergenceError: "diverged", PoseError: "pose_error"}.get(type(exc), "plant_error")
                msg = str(exc)
                step = _step_of(msg)
                rows.append({"rollout": i, "chunk": chunk["id"], "status": status, "fail_step": step,
                             "message": msg, "steps": step})
                results.append(None)
    return (rows, results) if logs else rows


def _step_of(msg: str) -> int:
    import re

    m = re.search(r"step (\d+)", msg)
    return int(m.group(1)) if m else -1


# ----------------------------------------------------------------------------------------
# Files: chunk rows, results, resume.
# ----------------------------------------------------------------------------------------
def _columns(sweep: Sweep) -> list[str]:
    return ["rollout", "chunk", *sweep.params, "status", "fail_step", "message", *_METRIC_KEYS]


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v) if v == v else ""  # NaN (no value: a failed rollout) as an empty cell
    if isinstance(v, (list, tuple)):
        return json.dumps(list(v))
    return str(v)


def _chunk_path(out: Path, cid: int) -> Path:
    return out / "chunks" / f"chunk-{cid:06d}.csv"


def _write_chunk(out: Path, sweep: Sweep, rows: list, cid: int) -> None:
    from .io import atomic_writer

    cols = _columns(sweep)
    pcols, mcols = sweep.params, _METRIC_KEYS
    with atomic_writer(_chunk_path(out, cid)) as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for row in rows:
            p = sweep.rollout(row["rollout"])[0]
            get = row.get
            # floats go to csv as repr (shortest round-trip text); NaN and absent as empty cells
            w.writerow([row["rollout"], row["chunk"], *[_fmt(p.get(c)) for c in pcols], row["status"],
                        row["fail_step"], row["message"],
                        *[None if (v := get(c)) is None or v != v else v for c in mcols]])


def _read_chunk(path: Path, cols: list, expect: list[int]) -> list[list[str]] | None:
    """A chunk file's rows if it is complete and belongs to this plan, else None (it is rerun)."""
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except OSError:
        return None
    if not rows or rows[0] != cols or [int(r[0]) for r in rows[1:]] != expect:
        return None
    return rows[1:]


def read_results(path) -> list[dict]:
    """The rows of a sweep's ``results.csv`` as dicts (metrics as floats, NaN where empty)."""
    with Path(path).open(newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:
        for k in _METRIC_KEYS + ["rollout", "chunk", "fail_step"]:
            if k in r:
                r[k] = float(r[k]) if r[k] != "" else math.nan
    return rows


def run_sweep(sweep: Sweep, out, workers: int | None = None, resume: bool = False, dask: str | None = None,
              overwrite: bool = False, progress: bool = True, figures: bool = True, echo=print) -> dict:
    """Run (or finish, with ``resume``) a sweep into folder ``out``; returns a summary dict.

    Chunks already on disk are not run again; each chunk finished here is written at once
    (atomically). ``workers`` local processes (default: the number of cores; 1 = in this
    process) or a Dask scheduler at ``dask`` run the chunks. At the end: ``results.csv``
    (every rollout, in order), ``summary.md``, figures, ``sweep.toml`` and ``config.toml``.
    An unreachable ``dask`` scheduler is a ConfigError before anything is written.
    """
    out = Path(out)
    resolved = sweep.resolved_toml()
    client = _dask_client(dask) if dask else None  # before anything is written: a failure leaves out untouched
    try:
        return _run_sweep(sweep, out, resolved, workers, resume, client, overwrite, progress, figures, echo)
    finally:
        if client is not None:
            client.close()


def _dask_client(address: str):
    """A ``distributed.Client`` connected to ``address`` within :data:`DASK_CONNECT_TIMEOUT` s, else ConfigError."""
    try:
        from distributed import Client
    except ImportError as exc:
        raise ConfigError(f"--dask: needs the distributed extra: pip install 'mecanum[distributed]' ({exc})") from None
    try:
        return Client(address, timeout=f"{DASK_CONNECT_TIMEOUT}s")
    except (OSError, TimeoutError, ValueError) as exc:
        why = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        raise ConfigError(f"--dask: cannot reach a Dask scheduler at {address} ({why})") from None


def _run_sweep(sweep, out, resolved, workers, resume, client, overwrite, progress, figures, echo) -> dict:
    from tqdm import tqdm

    from .experiment import write_config
    from .io import atomic_writer, prepare_output_dir

    if resume:
        old = out / "sweep.toml"
        if not old.is_file():
            raise ConfigError(f"--resume: {out} holds no sweep to resume (no sweep.toml); run without --resume")
        if old.read_text(encoding="utf-8") != resolved:
            raise ConfigError(f"--resume: {old} differs from this sweep file resolved now; the sweep or its base "
                              "config changed, so the finished chunks are not its results (use a new --out)")
    else:
        prepare_output_dir(out, overwrite=overwrite)
        if overwrite and (out / "chunks").is_dir():
            for f in (out / "chunks").glob("chunk-*.csv"):
                f.unlink()
    (out / "chunks").mkdir(exist_ok=True)
    if not resume:
        with atomic_writer(out / "sweep.toml") as fh:
            fh.write(resolved)
        write_config(config_from_dict(sweep.base), out / "config.toml",
                     note="The sweep's base configuration; sweep.toml beside it says what was varied.")
    chunks = plan(sweep)  # light: each chunk's rollouts are built only when it is run
    cols = _columns(sweep)
    done = {ch["id"] for ch in chunks if _read_chunk(_chunk_path(out, ch["id"]), cols, list(ch["indices"])) is not None}
    todo = [ch for ch in chunks if ch["id"] not in done]
    total = len(sweep)
    n_done = sum(len(ch["indices"]) for ch in chunks if ch["id"] in done)
    if resume:
        echo(f"resuming: {len(done)} of {len(chunks)} chunks ({n_done} rollouts) already done")
    bar = tqdm(total=total, initial=n_done, unit="rollout", desc=sweep.name, disable=not progress,
               dynamic_ncols=True)
    try:
        for cid, rows in _execute(todo, workers, client, lambda ch: materialize(sweep, ch)):
            _write_chunk(out, sweep, rows, cid)
            bar.update(len(rows))
    finally:
        bar.close()
    return finish_sweep(sweep, out, figures=figures, echo=echo)


def _execute(todo: list, workers: int | None, client=None, make=lambda ch: ch):
    """Yield (chunk id, rows) as chunks finish, here, in local processes, or on the Dask cluster of
    ``client`` (a connected ``distributed.Client``; docs/decisions.md#sweep-workers).

    ``make`` turns a ``todo`` entry into the runnable chunk (:func:`materialize`); only a few
    chunks are built ahead of the ones running (a bounded window), so memory does not grow
    with the sweep.
    """
    if not todo:
        return
    pending = iter(todo)
    if client is not None:
        from distributed import as_completed

        futures: dict = {}
        done = as_completed()

        def submit(n):
            for ch in itertools.islice(pending, n):
                fut = client.submit(run_chunk, make(ch), pure=False)
                futures[fut] = ch["id"]
                done.add(fut)

        submit(_DASK_WINDOW)
        for fut in done:
            cid = futures.pop(fut)
            rows = fut.result()
            submit(1)
            yield cid, rows
        return
    n = workers if workers is not None else (os.cpu_count() or 1)
    if n < 1:
        raise ConfigError(f"--workers: must be >= 1 (got {n})")
    if n == 1 or len(todo) == 1:
        for ch in todo:
            yield ch["id"], run_chunk(make(ch))
        return
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    n = min(n, len(todo))
    with ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("spawn")) as ex:
        running: dict = {}

        def fill():
            for ch in itertools.islice(pending, 2 * n - len(running)):
                running[ex.submit(run_chunk, make(ch))] = ch["id"]

        try:
            fill()
            while running:
                finished, _ = wait(running, return_when=FIRST_COMPLETED)
                for fut in finished:
                    cid = running.pop(fut)
                    yield cid, fut.result()
                fill()
        except BaseException:
            ex.shutdown(wait=False, cancel_futures=True)
            raise


#: Chunks handed to a Dask cluster ahead of the finished ones (enough to keep a cluster busy).
_DASK_WINDOW = 64


def finish_sweep(sweep: Sweep, out, figures: bool = True, echo=print) -> dict:
    """Assemble ``results.csv`` from the chunk files, write ``summary.md`` and figures; return the summary."""
    from .io import atomic_writer

    out = Path(out)
    chunks = plan(sweep)
    cols = _columns(sweep)
    all_rows = []
    for ch in chunks:
        rows = _read_chunk(_chunk_path(out, ch["id"]), cols, list(ch["indices"]))
        if rows is None:
            raise ConfigError(f"sweep: chunk {ch['id']} is missing from {out}/chunks; finish it with --resume")
        all_rows += rows
    all_rows.sort(key=lambda r: int(r[0]))
    with atomic_writer(out / "results.csv") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        w.writerows(all_rows)
    del all_rows  # (memory: the rows are read back as dicts next)
    results = read_results(out / "results.csv")
    summary = summarize(sweep, results)
    text = summary_table(sweep, results, summary)
    files = ["results.csv", "summary.md", "sweep.toml", "config.toml"]
    if figures:
        files += _figures(sweep, out, results, chunks)
    with atomic_writer(out / "summary.md") as fh:
        fh.write(f"# Sweep `{sweep.name}`\n\n```\n{text}\n```\n\nFiles: {', '.join(files)}\n")
    echo(text)
    echo(f"\nwrote {out}/: {' '.join(files)} chunks/")
    return summary


# ----------------------------------------------------------------------------------------
# Summary and figures.
# ----------------------------------------------------------------------------------------
def summarize(sweep: Sweep, results: list[dict]) -> dict:
    """Counts by status and the distribution (min, median, p95, max) of the main error metrics."""
    status: dict = {}
    for r in results:
        status[r["status"]] = status.get(r["status"], 0) + 1
    ok = [r for r in results if r["status"] == "ok"]
    dist = {}
    for key in ("max_position_error_m", "max_abs_ex_m", "max_abs_ey_m", "max_abs_ephi_rad", "rms_position_error_m"):
        v = np.array([r[key] for r in ok], dtype=float)
        if len(v):
            dist[key] = {"min": float(v.min()), "median": float(np.median(v)), "p95": float(np.percentile(v, 95)),
                         "max": float(v.max())}
    worst = sorted(ok, key=lambda r: -r["max_position_error_m"])[: max(sweep.worst, 5)]
    return {"rollouts": len(results), "status": status, "distribution": dist,
            "worst": [int(r["rollout"]) for r in worst]}


def _scale(key: str) -> tuple[float, str]:
    return (math.degrees(1.0), "deg") if key.endswith("_rad") else (1e3, "mm")


def summary_table(sweep: Sweep, results: list[dict], summary: dict) -> str:
    """The plain-text summary: status counts, error distributions, per-parameter medians, the worst rollouts."""
    lines = [f"sweep {sweep.name!r}: {summary['rollouts']} rollouts; "
             + ", ".join(f"{k} {v}" for k, v in sorted(summary["status"].items()))]
    head = f"{'metric':<26} {'min':>10} {'median':>10} {'p95':>10} {'max':>10}"
    lines += ["", head, "-" * len(head)]
    labels = {"max_position_error_m": "max position error", "max_abs_ex_m": "max |e_x|",
              "max_abs_ey_m": "max |e_y|", "max_abs_ephi_rad": "max |e_phi|",
              "rms_position_error_m": "rms position error"}
    for key, d in summary["distribution"].items():
        f, unit = _scale(key)
        lines.append(f"{labels[key] + ' (' + unit + ')':<26} " + " ".join(
            f"{f * d[s]:>10.3f}" for s in ("min", "median", "p95", "max")))
    for p in sweep.params:
        if p in sweep.random:
            continue  # continuous draws: see the distributions and the figures
        vals: dict = {}
        for r in results:
            vals.setdefault(r[p], None)
            if len(vals) > 12:
                break
        if len(vals) > 12:
            continue
        lines += ["", f"{p:<30} {'median max pos mm':>18} {'failed':>7}"]
        for v in vals:
            sel = [r for r in results if r[p] == v]
            ok = [r["max_position_error_m"] for r in sel if r["status"] == "ok"]
            med = f"{1e3 * float(np.median(ok)):.3f}" if ok else "-"
            lines.append(f"{str(v):<30} {med:>18} {sum(r['status'] != 'ok' for r in sel):>7}")
    worst = [results[i] for i in summary["worst"]]
    if worst:
        lines += ["", "worst rollouts (max position error):"]
        for r in worst:
            desc = ", ".join(f"{p}={_short(r[p])}" for p in sweep.params)
            lines.append(f"  #{int(r['rollout'])}: {1e3 * r['max_position_error_m']:.3f} mm  {desc}")
    return "\n".join(lines)


def _short(v: str) -> str:
    try:
        return f"{float(v):.4g}"
    except ValueError:
        return v


def _heat_axes(sweep: Sweep):
    """(learning-rate parameter or None, gain parameter or None) among the swept parameters."""
    lr = "network.learning_rate" if "network.learning_rate" in sweep.params else None
    gain = next((p for p in sweep.params if p.startswith("controller.") and p != "controller.type"
                 and p != "controller.schedule"), None)
    return lr, gain


def _figures(sweep: Sweep, out: Path, results: list[dict], chunks: list[dict]) -> list[str]:
    from .sweep_figures import save_error_distributions, save_heatmap, save_worst_paths

    files = []
    ok = [r for r in results if r["status"] == "ok"]
    if ok:
        save_error_distributions(ok, out / "errors.png")
        files.append("errors.png")
    lr, gain = _heat_axes(sweep)
    if lr or gain:
        save_heatmap(results, lr, gain, out / "heatmap.png")
        files.append("heatmap.png")
    worst = sorted(ok, key=lambda r: -r["max_position_error_m"])[: sweep.worst]
    if worst:
        runs = rerun(sweep, [int(r["rollout"]) for r in worst], chunks)
        save_worst_paths(runs, out / "worst_paths.png")
        files.append("worst_paths.png")
    return files


def rerun(sweep: Sweep, indices: list[int], chunks: list[dict] | None = None) -> list[tuple[int, object, object]]:
    """Rerun the given rollouts with full logs; returns (index, trajectory, Result) per rollout.

    ``chunks``: the sweep's :func:`plan` (made if not given). Uses the batch simulator with
    ``exact_exp`` (bit-identical to the single loop) where it applies; so the drawn paths are
    those the summary rows describe.
    """
    from .experiment import build_trajectory

    chunks = chunks if chunks is not None else plan(sweep)
    want = set(indices)
    found: dict = {}
    for ch in chunks:
        picked = [i for i in ch["indices"] if i in want]
        if not picked:
            continue
        sub = materialize(sweep, dict(ch, indices=picked))
        sel = sub["rollouts"]
        _rows, results = run_chunk(sub, logs=True, exact_exp=True)
        traj = build_trajectory(chunk_configs(sub)[0])
        for r, res in zip(sel, results):
            found[r[0]] = (r[0], traj, res)
    return [found[i] for i in indices if i in found]
