"""The map rule of ``more-rls``: the full quadratic where it is affordable, the low-rank
quadratic above (issue 37).

The thesis's RLS tracks a belief over all ``D = 1 + d + d(d+1)/2`` coefficients of the
full quadratic, at ``O(D^2)`` per sample: 1,326 coefficients at d = 50, 5,151 at d = 100,
where one ask+tell costs 1-50 s of CPU (``reach docs bench-scaling``) and a protocol run
hours to days. Above :data:`FULL_MAX_DIM` the rule gives the structured model of
:mod:`more.maps.lowrank` instead: a diagonal plus a rank-``rank`` part on the pool's
principal Hessian directions, ``D = 1 + 2d + k(k+1)/2`` (321 at d = 100, rank 15), at
about 17 ms per ask+tell there with its batch of 17 (``reach bench scaling --dims 100``
on a 2-core AMD EPYC; 23 ms with the batch of 50 it had before issue 37's batch rule,
:func:`more.registry.table.recursive_samples`). So
``more-rls`` at d <= 50 is the thesis's algorithm on the full quadratic, as before, and at
d > 50 it is the same optimiser as ``more-rls-lowrank`` (bit for bit:
``tests/more/test_map_by_dim.py``).

The threshold is the largest dimension of the protocol at which the full model's runs were
afforded (v1's boards at d = 50 hold them). A least-change update (the previous model as
the prior, the Frobenius norm of the change as the penalty: Powell 2004), the other form
issue 37 names for large d, was measured at d = 50 and rejected: it took 1.7 times
more-rls's episodes to 1 cm on viapoint-10x5 (``docs/lab/step-control.md``).
"""

from __future__ import annotations

from more.maps import FeatureMap, MapRule
from more.maps.full import FullMap
from more.maps.lowrank import RECURSIVE_RANK, LowRank, LowRankMap

FULL_MAX_DIM = 50
"""The largest dimension at which :class:`FullOrLowRank` gives the full quadratic."""


class FullOrLowRank(MapRule):
    """The full quadratic up to :data:`FULL_MAX_DIM`, the low-rank quadratic of rank
    ``rank`` above (module doc)."""

    def __init__(self, *, rank: int = RECURSIVE_RANK) -> None:
        self.rank = LowRank(rank=rank).rank  # validates rank

    def at(self, dim: int, n: int = 0) -> FeatureMap:
        if dim <= FULL_MAX_DIM:
            return FullMap(dim)
        return LowRankMap.of_rank(dim, self.rank)
