"""The search of ``gbump explore``: which points to evaluate, in batches, on one executor.

The presets (the default among them) and the base are evaluated first,
always. Then, if the budget covers every point of the space besides them,
the grid; otherwise Optuna's NSGA-II sampler over the same axes, one generation
(:data:`POPULATION` points) per batch. Every batch is asked for in full and
told in the order it was asked, so the points chosen depend on the seed and
the figures only, never on which worker finished first: a local pool and a
Dask cluster choose the same points.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

from gbump.model.config import EngineConfig
from gbump.model.errors import ConfigError
from gbump.model.presets import PRESETS, preset_config

from gbump.testbench.explore.evaluate import cached_point, evaluate_point, point_key, store_point
from gbump.testbench.explore.front import OBJECTIVES

__all__ = ["POPULATION", "Exploration", "explore"]

POPULATION = 16
_ASKS_PER_POINT = 50  # contradicting fields are asked again; this bounds the retries


@dataclass
class Exploration:
    """The evaluated points (one flat dict each, in evaluation order) and how they were found."""

    rows: list = field(default_factory=list)
    method: str = "grid"
    evaluated: int = 0
    cached: int = 0
    seconds: float = 0.0


def _mandatory(base: EngineConfig) -> dict:
    points = {name: preset_config(name) for name in PRESETS}
    if all(base != cfg for cfg in points.values()):
        points["base"] = base
    return points


class _Runner:
    """Evaluates batches of configurations, through the cache, on the executor."""

    def __init__(self, scenes, size, executor, resume, progress):
        self.scenes, self.size, self.executor = tuple(scenes), tuple(size), executor
        self.resume, self.progress = resume, progress
        self.result = Exploration()
        self.by_digest = {}

    def run(self, named, source) -> list:
        """Rows of ``named`` ((name, cfg) pairs), evaluating the configurations not yet seen."""
        todo, keys = [], {}
        for name, cfg in named:
            digest = cfg.digest()
            if digest in self.by_digest or digest in keys:
                continue
            keys[digest] = point_key(cfg, self.scenes, self.size)
            row = cached_point(keys[digest]) if self.resume else None
            if row is not None:
                self.result.cached += 1
                self._add(name, cfg, source, row, cached=True)
            else:
                todo.append((name, cfg))
        jobs = [(_fields(cfg), self.scenes, self.size) for _, cfg in todo]

        def finished(i, row):
            # Stored as each point finishes, so that an interrupted run resumes from there.
            store_point(keys[todo[i][1].digest()], row)
            if self.progress is not None:
                self.progress()

        figures = self.executor.map(evaluate_point, jobs, progress=finished)
        for (name, cfg), row in zip(todo, figures):
            self.result.evaluated += 1
            self._add(name, cfg, source, row, cached=False)
        for name, cfg in named:
            if name and not self.by_digest[cfg.digest()]["name"]:
                self.by_digest[cfg.digest()]["name"] = name
        return [self.by_digest[cfg.digest()] for _, cfg in named]

    def _add(self, name, cfg, source, figures, cached):
        row = {"name": name, "digest": cfg.digest(), "source": source, "cached": cached, **_fields(cfg), **figures}
        self.by_digest[row["digest"]] = row
        self.result.rows.append(row)


def _fields(cfg):
    return {f.name: getattr(cfg, f.name) for f in dataclasses.fields(cfg)}


def explore(space, budget: int, scenes, size, executor, *, resume: bool = False, seed: int = 0,
            progress=None) -> Exploration:
    """Evaluate at most ``budget`` distinct points of ``space`` (the presets and the base first)."""
    start = time.perf_counter()
    runner = _Runner(scenes, size, executor, resume, progress)
    mandatory = _mandatory(space.base)
    if budget < len(mandatory):
        raise ConfigError(f"--budget must be at least {len(mandatory)}, the presets and the base "
                          f"({', '.join(mandatory)}), not {budget}")
    runner.run(list(mandatory.items()), "preset")
    if space.size + len(mandatory) <= budget:
        runner.run([("", cfg) for cfg in space.grid()], "grid")
        runner.result.method = "grid"
    else:
        _nsga2(space, budget, runner, mandatory, seed)
        runner.result.method = f"NSGA-II (population {POPULATION}, seed {seed})"
    runner.result.seconds = time.perf_counter() - start
    return runner.result


def _distributions(space):
    import optuna

    dists = {}
    for name, values in space.axes.items():
        ints = all(isinstance(v, int) and not isinstance(v, bool) for v in values)
        if ints and values == list(range(values[0], values[-1] + 1)):
            dists[name] = optuna.distributions.IntDistribution(values[0], values[-1])
        else:
            dists[name] = optuna.distributions.CategoricalDistribution(values)
    return dists


def _nsga2(space, budget, runner, mandatory, seed):
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = optuna.samplers.NSGAIISampler(population_size=POPULATION, seed=seed)
    study = optuna.create_study(directions=[goal for _, goal in OBJECTIVES], sampler=sampler)
    dists = _distributions(space)
    for cfg in mandatory.values():
        if space.contains(cfg):
            study.enqueue_trial(space.params(cfg))
    asks = 0
    while len(runner.by_digest) < budget and asks < _ASKS_PER_POINT * budget:
        batch, fresh = [], set()
        while len(batch) < POPULATION and len(runner.by_digest) + len(fresh) < budget \
                and asks < _ASKS_PER_POINT * budget:
            trial = study.ask(dists)
            asks += 1
            cfg = space.config(trial.params)
            if cfg is None:
                study.tell(trial, state=optuna.trial.TrialState.FAIL)
                continue
            batch.append((trial, cfg))
            if cfg.digest() not in runner.by_digest:
                fresh.add(cfg.digest())
        if not batch:
            break
        rows = runner.run([("", cfg) for _, cfg in batch], "NSGA-II")
        for (trial, _), row in zip(batch, rows):
            study.tell(trial, [row[name] for name, _ in OBJECTIVES])
