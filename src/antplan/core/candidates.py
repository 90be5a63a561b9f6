"""Candidate generators: how a domain widens Alg. 1's alternate goal states (issue 15).

A generator is named ``NAME`` or ``NAME:K`` (``K`` a small non-negative integer). ``alg1`` (the
default, the paper's Alg. 1) takes no ``K``. Which other names exist is up to the domain
(:attr:`Domain.candidate_generators`, a mapping name -> (default K, description)); this module
only reads the spelling and gives the canonical form (``NAME:K``, or ``alg1``), so every stage
and every saved configuration spells a generator the same way.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass

from antplan.core.errors import AntplanError

ALG1 = "alg1"
"""The default generator: Alg. 1's candidates, nothing more."""
MAX_K = 3
"""Largest ``K`` of a generator (the candidates grow like (blocks x free locations)^K)."""
_SPELLING = re.compile(r"^([a-z][a-z0-9-]*)(?::(\d{1,3}))?$")


@dataclass(frozen=True)
class GeneratorSpec:
    """A parsed generator: ``name`` and ``k`` (0 for ``alg1``)."""

    name: str
    k: int = 0

    def __str__(self) -> str:
        return ALG1 if self.name == ALG1 else f"{self.name}:{self.k}"


def spelling(known: Mapping[str, tuple[int, str]]) -> str:
    """How the generators of ``known`` are written, for error messages."""
    return ", ".join(n if n == ALG1 else f"{n}[:K]" for n in known)


class GeneratorError(AntplanError):
    """A generator spelling no domain offers: ``problem`` says what was expected."""

    def __init__(self, text: str, problem: str):
        self.text, self.problem = text, problem
        super().__init__(f"candidate generator '{text}': {problem}")


def parse_generator(text: str, known: Mapping[str, tuple[int, str]]) -> GeneratorSpec:
    """The generator ``text`` names, checked against ``known`` (name -> (default K, what it
    does)); a one-line :class:`GeneratorError` naming the value and what was expected."""
    m = _SPELLING.match(str(text).strip().lower())
    expected = f"expected one of {spelling(known)} with K from 0 to {MAX_K}"
    if m is None or m.group(1) not in known:
        raise GeneratorError(text, expected)
    name, k = m.group(1), m.group(2)
    if name == ALG1:
        if k is not None:
            raise GeneratorError(text, f"alg1 takes no K ({expected})")
        return GeneratorSpec(ALG1, 0)
    k = known[name][0] if k is None else int(k)
    if not 0 <= k <= MAX_K:
        raise GeneratorError(text, expected)
    return GeneratorSpec(name, k)
