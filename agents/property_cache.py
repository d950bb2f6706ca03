"""The learned planners' memory of subgoal properties: each frontier evaluated once, batched.

:class:`SubgoalPropertyCache` asks the estimator (:mod:`agents.learning.estimator`) for
the ``P_S``, ``R_S`` and ``R_E`` of the frontiers new in a step, one batch per step, and
carries them along each frontier's lineage (merges take the most hopeful parent, a
continuation averages its views). :class:`agents.learned.LearnedRule` holds one per
episode; the rules are described in :mod:`agents.lsa_lsp`.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from agents.frontier_agent import AssignmentProblem
from agents.learning.features import IMAGE_SHAPE, map_context, subgoal_inputs
from agents.lsp import SubgoalProps

__all__ = ["SubgoalPropertyCache"]


class SubgoalPropertyCache:
    """``P_S``, ``R_S``, ``R_E`` of frontiers by id, evaluated once, batched per step.

    Args:
        estimator: A :class:`~agents.learning.estimator.SubgoalEstimator` (or anything with
            its ``estimate(images, positions)``; one whose ``map_context`` is true is also
            given the team map's crops, ``estimate(images, positions, maps)``).
        image_shape: ``(height, width)`` of the stored-resolution images fed to it.
        reestimate_ratio: Evaluate a frontier again when the nearest robot is closer to it
            than this fraction of its distance at the last evaluation (a nearer view);
            ``None``: never (the reference evaluates each frontier once).
        p_logit_bias: Added to the network's ``P_S`` logit (a recalibration; 0: none).
        view_weight: Weight of a new view's estimate of a frontier that continues one
            already evaluated (exactly one evaluated lineage parent, or a re-evaluation
            from a nearer view) against the properties it continues: ``1`` keeps the new
            estimate alone (the reference), ``0.5`` averages the two. Each estimate of a
            subgoal is a noisy reading of the same quantities, so the weighted mean
            carries the earlier views along the frontier's lineage.

    Attributes:
        evaluated: Frontier evaluations so far (re-evaluations included).
        reestimated: Re-evaluations of unchanged frontiers from a nearer view.
        inherited: Merged frontiers that took a parent's properties.
        inference_s: Seconds spent in the network (and input preparation).
        inference_steps: Steps that evaluated at least one frontier.
    """

    def __init__(
        self,
        estimator: Any,
        image_shape: tuple[int, int] = IMAGE_SHAPE,
        reestimate_ratio: float | None = None,
        p_logit_bias: float = 0.0,
        view_weight: float = 1.0,
    ) -> None:
        """Start empty."""
        self.estimator = estimator
        self.p_logit_bias = p_logit_bias
        self.view_weight = float(view_weight)
        self.image_shape = image_shape
        self.reestimate_ratio = reestimate_ratio
        self._props: dict[int, tuple[float, float, float]] = {}
        #: Frontier id -> nearest robot's distance when it was last evaluated [cells].
        self._seen_from: dict[int, float] = {}
        self.evaluated = 0
        self.reestimated = 0
        self.inherited = 0
        self.inference_s = 0.0
        self.inference_steps = 0

    def props(
        self,
        problem: AssignmentProblem,
        parents: dict[int, tuple[tuple[int, float], ...]] | None = None,
    ) -> SubgoalProps:
        """Properties of ``problem.frontiers``, evaluating the new ones now.

        Args:
            problem: The step's candidates.
            parents: Lineage of the new frontiers (:func:`agents.commitment.frontier_parents`);
                a frontier with two or more evaluated parents (a merge) takes the
                properties of the one with the highest ``P_S`` if that exceeds its own;
                one with a single evaluated parent (a continuation) takes the
                ``view_weight`` mean of its own estimate and the parent's.
        """
        frontiers = problem.frontiers
        new = [k for k, f in enumerate(frontiers) if int(f.id) not in self._props]
        # Only re-evaluation needs each frontier's nearest robot distance.
        nearest = None
        repeat: set[int] = set()
        if self.reestimate_ratio is not None and frontiers:
            nearest = problem.to_frontier.min(axis=0)
            repeat = {
                k
                for k, f in enumerate(frontiers)
                if int(f.id) in self._props
                and nearest[k] < self.reestimate_ratio * self._seen_from[int(f.id)]
            }
            new = sorted([*new, *repeat])
        if new:
            started = time.perf_counter()
            view = problem.view
            closest = np.argmin(problem.to_frontier[:, new], axis=0)
            wants_maps = bool(getattr(self.estimator, "map_context", False))
            images, positions, order, seen_by = [], [], [], []
            for robot in sorted({int(r) for r in closest}):
                mine = [new[j] for j in np.flatnonzero(closest == robot)]
                points = np.array([frontiers[k].point for k in mine], dtype=np.int64)
                obs = problem.observations[view.agents[robot]]
                if "panorama" not in obs:
                    raise ValueError("LSA-LSP needs the panorama: make the env with camera=True")
                img, pos = subgoal_inputs(
                    obs["panorama"], view.positions[robot], points, view.goal_cell, self.image_shape
                )
                images.append(img)
                positions.append(pos)
                order.extend(mine)
                seen_by.extend([robot] * len(mine))
            extra = ()
            if wants_maps:  # one call: the map's block means are made once per step
                points = np.array([frontiers[k].point for k in order], dtype=np.int64)
                extra = (map_context(view.known, view.positions[seen_by], points),)
            prob, success, exploration = self.estimator.estimate(
                np.concatenate(images), np.concatenate(positions), *extra
            )
            if self.p_logit_bias:
                with np.errstate(divide="ignore"):
                    logit = np.log(prob) - np.log1p(-prob)
                prob = 1.0 / (1.0 + np.exp(-(logit + self.p_logit_bias)))
            for j, k in enumerate(order):
                fid = int(frontiers[k].id)
                own = (float(prob[j]), float(success[j]), float(exploration[j]))
                if nearest is not None:
                    self._seen_from[fid] = float(nearest[k])
                if k in repeat:  # the same frontier, seen from nearer
                    self._props[fid] = self._blend(own, self._props[fid])
                    continue
                known = [
                    self._props[p] for p, _ in (parents or {}).get(fid, ()) if p in self._props
                ]
                if len(known) >= 2:
                    best = max(known, key=lambda v: v[0])
                    if best[0] > own[0]:
                        own = best
                        self.inherited += 1
                elif known:
                    own = self._blend(own, known[0])
                self._props[fid] = own
            self.evaluated += len(order)
            self.reestimated += len(repeat)
            self.inference_steps += 1
            self.inference_s += time.perf_counter() - started
        values = np.array([self._props[int(f.id)] for f in frontiers], dtype=np.float64)
        values = values.reshape(len(frontiers), 3)
        return SubgoalProps(values[:, 0], values[:, 1], values[:, 2])

    def _blend(
        self, own: tuple[float, float, float], before: tuple[float, float, float]
    ) -> tuple[float, float, float]:
        """``view_weight`` of a new estimate plus the rest of the one it continues."""
        w = self.view_weight
        if w == 1.0:
            return own
        p, s, e = (w * a + (1.0 - w) * b for a, b in zip(own, before, strict=True))
        return (p, s, e)
