"""The :class:`ADG`: the data class plus the methods that hand it to its consumers.

Kept apart from :mod:`mapf_gym.adg.graph` so that the data class never imports its
consumers (tracker, features, export, passing orders): they import the data class, this
module imports them, and :mod:`mapf_gym.adg.build` returns instances of it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from mapf_gym.adg.export import to_networkx
from mapf_gym.adg.features import adg_features
from mapf_gym.adg.graph import ADGData
from mapf_gym.adg.passing import PassingOrders, check_structure, isolated_marks, passing_orders
from mapf_gym.adg.tracker import ADGTracker

if TYPE_CHECKING:  # pragma: no cover
    import networkx

    from mapf_gym.robot import RobotModel


class ADG(ADGData):
    """The Action Dependency Graph of a plan: :class:`ADGData` plus its consumers.

    See :class:`~mapf_gym.adg.graph.ADGData` for the arrays.
    """

    def __init__(self, *args: Any, **kwargs: Any):
        super().__init__(*args, **kwargs)
        self._features: dict[str, float | int] | None = None
        self._passing: dict[str, PassingOrders] = {}

    def tracker(self) -> ADGTracker:
        """Fresh execution bookkeeping (nothing complete yet)."""
        return ADGTracker(self)

    def features(self, robot_model: RobotModel | None = None) -> dict[str, float | int]:
        """The ADG features (see :func:`mapf_gym.adg.features.adg_features`)."""
        if robot_model is not None:
            return adg_features(self, robot_model)
        if self._features is None:
            self._features = adg_features(self)
        return dict(self._features)

    def to_networkx(self) -> networkx.DiGraph:
        """The ADG as a ``networkx.DiGraph`` (see :func:`mapf_gym.adg.export.to_networkx`)."""
        return to_networkx(self)

    def passing_orders(self, structure: str = "isolated") -> PassingOrders:
        """The switchable type-2 dependencies (built on first use, then shared).

        See :class:`mapf_gym.adg.passing.PassingOrders`; ``structure`` is one of
        :data:`mapf_gym.adg.passing.STRUCTURES`.
        """
        if structure not in self._passing:
            check_structure(structure)
            marks = None  # the consecutive structure opens only the isolated one's pairs
            if structure != "isolated":
                marks = isolated_marks(self.passing_orders("isolated"))
            self._passing[structure] = passing_orders(self, structure=structure, candidates=marks)
        return self._passing[structure]
