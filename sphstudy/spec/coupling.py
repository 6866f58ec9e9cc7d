"""Group coupling (docs/model.md sections 5-6): the ways a spec writes it, and the one
table they all become.

A spec names a ``mode`` (``welded``, ``disconnected``, ``partial`` with a ``factor``) or
gives SPHINX's settings (``disconnect_objects`` and ``factors`` per group pair). Both are
turned into one :class:`CouplingTable`, so two spellings of the same coupling (``welded``
and ``partial`` at factor 0, say) are one run.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

from .types import Real, SpecModel

__all__ = ["Coupling", "CouplingTable", "DisconnectFactor"]

#: The tension criteria (``solver.TENSION_CODES``) and failure models.
Tension = Literal["normal_stress", "pressure", "separation"]
Failure = Literal["none", "pmin"]
#: Which pair terms a weight outside [0, 1] scales (docs/model.md section 5).
Weighting = Literal["stress_only", "every_term"]


class DisconnectFactor(SpecModel):
    """Partial coupling between two groups in tension: w_ij = 1 - factor (docs/model.md section 5)."""

    groups: Annotated[list[str], Field(min_length=2, max_length=2)] = Field(
        description="The two (different) group names this factor applies to, in either order."
    )
    factor: Real = Field(
        description="Disconnect factor f: 0 fully coupled, 1 fully disconnected; values outside "
        "[0, 1] are allowed (over-coupling, or pushing apart in tension)."
    )

    @field_validator("groups")
    @classmethod
    def _two_different(cls, groups: list[str]) -> list[str]:
        if groups[0] == groups[1]:
            raise ValueError(f"the two groups must differ (got {groups[0]!r} twice)")
        return groups


class Coupling(SpecModel):
    """How groups of regions interact across their interfaces (docs/model.md sections 5-6).

    Either name a `mode` (what a study sweeps) or give the SPHINX settings
    (`disconnect_objects`, `factors`) directly; not both. Both become one
    :class:`CouplingTable` (:meth:`table`).
    """

    mode: Literal["welded", "disconnected", "partial"] | None = Field(
        default=None,
        description="Shorthand for the group coupling: `welded` (no disconnects), "
        "`disconnected` (every group pair at factor 1), `partial` (every group pair at "
        "`factor`). Absent: use `disconnect_objects` and `factors` as in SPHINX.",
    )
    factor: Real | None = Field(
        default=None,
        description="The disconnect factor of mode `partial`, for every group pair: 0 fully "
        "coupled, 1 fully disconnected; values outside [0, 1] are allowed. The modes "
        "`welded` and `disconnected` ignore it (so a study can sweep mode and factor "
        "as a product).",
    )
    disconnect_objects: bool = Field(
        default=False,
        description="Weaken pairs in tension between particles of different groups.",
    )
    factors: list[DisconnectFactor] = Field(
        default=[],
        description="Disconnect factor per group pair; a pair without one is fully "
        "disconnected. Needs `disconnect_objects`.",
    )
    disconnect_damage: bool = Field(
        default=False, description="Cut pairs in tension where either particle has failed."
    )
    tension: Tension = Field(
        default="normal_stress",
        description="Criterion deciding that a pair is in tension: its normal stress, the "
        "pressure sum, or the pair opening.",
    )
    failure: Failure = Field(
        default="none",
        description="Failure model: `none` (pressure cutoff only) or `pmin` (a particle "
        "reaching pmin is failed from then on).",
    )
    weighting: Weighting = Field(
        default="stress_only",
        description="Which pair terms a weight w = 1 - f outside [0, 1] (a factor below 0 "
        "or above 1) multiplies: `stress_only` (the stress force and its work; density, "
        "strain rate, viscosity and artificial stress take w held in [0, 1]) or "
        "`every_term` (every pair term, which runs away for large factors). Factors in "
        "[0, 1] are the same run either way.",
    )

    def table(self, groups: list[str]) -> CouplingTable:
        """The normalised coupling of a spec whose groups are ``groups`` (in order)."""
        if self.mode is not None:
            default = {"welded": 0.0, "disconnected": 1.0, "partial": self.factor}[self.mode]
        else:
            default = 1.0 if self.disconnect_objects else 0.0
        given = {frozenset(item.groups): item.factor for item in self.factors}
        weights = tuple(
            tuple(1.0 if a == b else 1.0 - given.get(frozenset((a, b)), default) for b in groups)
            for a in groups)
        outside = any(not 0.0 <= w <= 1.0 for row in weights for w in row)
        return CouplingTable(groups=tuple(groups), weights=weights, tension=self.tension,
                             disconnect_damage=self.disconnect_damage, failure=self.failure,
                             weighting=self.weighting if outside else "stress_only")


class CouplingTable(BaseModel):
    """Every way of writing a coupling, normalised: what a study hashes, what the scene
    hands to the solver (``solver.PairCoupling``) and what the pair loop reads.

    ``weights[a][b]`` is the weight ``w = 1 - f`` of a pair in tension between groups a
    and b (``groups`` order; 1 on the diagonal); ``welded`` is all ones, ``disconnected``
    zero off the diagonal. ``weighting`` matters only for weights outside [0, 1]; with
    none it is ``stress_only`` whatever the spec says, so that both spellings hash alike.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    groups: tuple[str, ...]
    weights: tuple[tuple[float, ...], ...]
    tension: Tension
    disconnect_damage: bool
    failure: Failure
    weighting: Weighting

    @property
    def disconnects(self) -> bool:
        """Whether any pair of groups is weakened in tension."""
        return any(w != 1.0 for row in self.weights for w in row)
