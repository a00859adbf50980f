"""A generational GP loop built from the operators of :mod:`btc.gp`.

Used three ways: for T0 when no single action helps, for the action slot of a new rule when no
single action is a strict improvement (DESIGN.md §7 steps 1 and 3), and for the pure-GP baseline
(``btc learn --method gp``) that evolves whole trees from scratch.

One generation: keep the ``elite`` best distinct trees; fill the rest of the population with
offspring of selected parents: one-point crossover with probability ``crossover_rate``, then
mutation with probability ``mutation_rate`` of ``annealed_mutations(g, G, mutations_max)`` nodes
(many in the first generation, one in the last: the paper's simulated-annealing schedule); both
guarded by the size and depth limits (an offspring over a limit is replaced by its parent).
An offspring identical to one already in the new population is replaced by a fresh random tree
(an "immigrant"), which keeps the population from collapsing onto one tree.
"""

from __future__ import annotations

import random
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from btc import gp
from btc.ast import Node

__all__ = ["GPSettings", "GPResult", "SELECTIONS", "evolve"]

SELECTIONS = ("naive", "rank", "diversity")


@dataclass(frozen=True)
class GPSettings:
    """Parameters of one GP run (the defaults are the ones `btc learn` uses for a rule's slot)."""

    population: int = 10
    generations: int = 6
    selection: str = "rank"
    p_c: float = 0.5
    elite: int = 2
    crossover_rate: float = 0.5
    mutation_rate: float = 0.7
    mutations_max: int = 3
    max_depth: int = 3
    max_size: int = 7
    init_depth: int = 2

    def __post_init__(self) -> None:
        if self.selection not in SELECTIONS:
            raise ValueError(f"selection must be one of {SELECTIONS}")
        if self.population < 2 or self.generations < 1:
            raise ValueError("population must be at least 2 and generations at least 1")


@dataclass(frozen=True)
class GPResult:
    best: Node
    fitness: float
    generations: int


def _select(
    settings: GPSettings,
    population: Sequence[Node],
    fitnesses: Sequence[float],
    rng: random.Random,
    k: int,
) -> list[Node]:
    if settings.selection == "naive":
        return gp.select_naive(population, fitnesses, rng, k)
    if settings.selection == "rank":
        return gp.select_rank_space(population, fitnesses, rng, k, settings.p_c)
    return gp.select_diversity_rank(population, fitnesses, rng, k, settings.p_c)


def initial_population(
    prims: gp.Primitives, rng: random.Random, settings: GPSettings, seeds: Sequence[Node] = ()
) -> list[Node]:
    """``seeds`` first, then ramped half-and-half (Koza): depths 1..init_depth, grow and full
    alternating."""
    population = list(seeds)[: settings.population]
    i = 0
    while len(population) < settings.population:
        depth = 1 + i % max(1, settings.init_depth)
        method = "grow" if (i // max(1, settings.init_depth)) % 2 == 0 else "full"
        population.append(
            gp.generate(prims, rng, method, max_depth=depth + 1, max_size=settings.max_size)
        )
        i += 1
    return population


def _immigrants(
    offspring: list[Node],
    seen: set[Node],
    prims: gp.Primitives,
    rng: random.Random,
    settings: GPSettings,
) -> list[Node]:
    """Offspring with duplicates replaced by fresh random trees.

    Without this a population can collapse onto copies of one tree: once every individual is
    the single leaf ``right`` (a common local optimum, the only thing that moves at all), node
    mutation and crossover of single nodes can produce nothing else.  Duplicates cost no
    episodes (the cache) but waste the population's slots."""
    out = []
    for i, child in enumerate(offspring):
        if child in seen:
            depth = 2 + i % max(1, settings.init_depth)
            method = "grow" if i % 2 else "full"
            child = gp.generate(prims, rng, method, max_depth=depth, max_size=settings.max_size)
        seen.add(child)
        out.append(child)
    return out


def evolve(
    prims: gp.Primitives,
    fitness_of: Callable[[Sequence[Node]], list[float]],
    rng: random.Random,
    settings: GPSettings,
    *,
    stop: Callable[[float], bool] = lambda f: f >= 1.0,
    seeds: Sequence[Node] = (),
    on_generation: Callable[[int, float, float], None] | None = None,
) -> GPResult:
    """Evolve until ``stop(best fitness)`` or the last generation; return the best tree seen.

    ``fitness_of`` scores a batch (the whole population at once, so it can run in parallel).
    ``on_generation(g, best, mean)`` is called after each generation is scored.
    """
    crossover = gp.depth_limit(settings.max_depth)(gp.size_limit(settings.max_size)(gp.crossover))
    mutate = gp.depth_limit(settings.max_depth)(gp.size_limit(settings.max_size)(gp.mutate))
    population = initial_population(prims, rng, settings, seeds)
    fitnesses = fitness_of(population)
    best_i = max(range(len(population)), key=lambda i: (fitnesses[i], -i))
    best, best_fitness = population[best_i], fitnesses[best_i]
    generation = 0
    while True:
        if on_generation is not None:
            on_generation(generation, best_fitness, sum(fitnesses) / len(fitnesses))
        if stop(best_fitness) or generation + 1 >= settings.generations:
            break
        n_mut = gp.annealed_mutations(generation, settings.generations, settings.mutations_max)
        elites = gp.elite(population, fitnesses, settings.elite)
        k = settings.population - len(elites)
        parents = _select(settings, population, fitnesses, rng, k + (k % 2))
        offspring: list[Node] = []
        for i in range(0, len(parents), 2):
            a, b = parents[i], parents[i + 1]
            if rng.random() < settings.crossover_rate:
                a, b = crossover(a, b, rng)
            if rng.random() < settings.mutation_rate:
                a = mutate(a, rng, n_mut, prims)
            if rng.random() < settings.mutation_rate:
                b = mutate(b, rng, n_mut, prims)
            offspring.extend((a, b))
        population = elites + _immigrants(offspring[:k], set(elites), prims, rng, settings)
        fitnesses = fitness_of(population)
        generation += 1
        for i, f in enumerate(fitnesses):
            if f > best_fitness:
                best, best_fitness = population[i], f
    return GPResult(best, best_fitness, generation + 1)
