"""The paper's published values (Table 1, Table 2, figures' headline numbers).

Used only to compare the model's results with the paper's, never to compute
a result.
"""
from __future__ import annotations

from functools import lru_cache
from importlib import resources

import tomllib

__all__ = ["published"]


@lru_cache(maxsize=1)
def published() -> dict:
    """The published values, paper units (ft, lb, s, deg, hp)."""
    with resources.files("hla_mj").joinpath("paper/published_values.toml").open("rb") as f:
        return tomllib.load(f)
