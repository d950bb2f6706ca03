"""Imitation warm start of a move policy (``python -m agents.rl.train --bc-steps N``).

Before PPO, the policy is trained by behaviour cloning to take the move the navigation
layer would take toward the goal through unknown space: the one-hot at the end of the
view's vector (``ObservationConfig(progress="navigator")``; the optimistic planner's
drive to the goal). Following that move alone reaches the goal on every validation map
tried (``agents/rl/observations.py``), so the warm start gives PPO a policy that arrives
and leaves it to learn where to do better; without it, PPO's greedy policy in the office
kept looping where the sampled one wandered out (``agents/rl/weights/NOTES.md``).

:func:`collect` rolls the training ``VecEnv`` out with the teacher's moves, replacing a
fraction ``explore`` of them by random legal moves so that states off the teacher's path
are labelled too; :func:`clone` fits the policy's action distribution (features and actor
head) to the teacher's moves by masked cross-entropy. The value head is left to PPO.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["clone", "collect", "teacher_moves"]


def teacher_moves(vectors: np.ndarray, num_actions: int) -> np.ndarray:
    """The navigation layer's move of each row: the argmax of the vector's last one-hot."""
    return np.argmax(np.asarray(vectors)[:, -num_actions:], axis=1)


def collect(
    vec: Any, steps: int, num_actions: int, explore: float = 0.2, seed: int = 0
) -> dict[str, np.ndarray]:
    """Roll ``vec`` (a :class:`~agents.rl.vec_env.MultiRobotVecEnv`) out with the teacher.

    Args:
        vec: The training ``VecEnv`` (unwrapped: no reward normalisation needed).
        steps: Robot-steps (slots x env steps) to record, at least.
        num_actions: Size of the action space.
        explore: Fraction of the moves replaced by a random legal move.
        seed: Seed of the exploration draws.

    Returns:
        ``{"obs/KEY": stacked observations, "masks": bool[N, A], "actions": int64[N]}``,
        the actions being the teacher's (also where another move was played).
    """
    rng = np.random.default_rng(seed)
    obs = vec.reset()
    chunks: dict[str, list[np.ndarray]] = {f"obs/{k}": [] for k in obs}
    chunks["masks"], chunks["actions"] = [], []
    recorded = 0
    while recorded < steps:
        masks = np.stack(vec.env_method("action_masks")).astype(bool)
        teacher = teacher_moves(obs["vector"], num_actions)
        for k, v in obs.items():
            chunks[f"obs/{k}"].append(np.asarray(v).copy())
        chunks["masks"].append(masks)
        chunks["actions"].append(teacher)
        played = teacher.copy()
        for i in np.flatnonzero(rng.random(len(played)) < explore):
            legal = np.flatnonzero(masks[i])
            if legal.size:
                played[i] = int(rng.choice(legal))
        obs, _, _, _ = vec.step(played)
        recorded += len(played)
    return {k: np.concatenate(v) for k, v in chunks.items()}


def clone(
    policy: Any,
    data: dict[str, np.ndarray],
    epochs: int = 3,
    batch_size: int = 256,
    learning_rate: float = 1e-3,
    seed: int = 0,
) -> list[dict[str, float]]:
    """Fit ``policy``'s masked action distribution to the teacher's moves.

    Returns:
        Per epoch: ``{"epoch", "loss", "accuracy"}`` (accuracy: the greedy masked move
        equals the teacher's, on the epoch's batches before each update).
    """
    import torch

    rng = np.random.default_rng(seed)
    n = len(data["actions"])
    keys = [k for k in data if k.startswith("obs/")]
    params = [p for p in policy.parameters() if p.requires_grad]
    optimizer = torch.optim.Adam(params, lr=learning_rate)
    policy.set_training_mode(True)
    history = []
    for epoch in range(epochs):
        order = rng.permutation(n)
        losses, hits = [], 0
        for start in range(0, n, batch_size):
            idx = order[start : start + batch_size]
            obs = {k[4:]: data[k][idx] for k in keys}
            obs_tensor, _ = policy.obs_to_tensor(obs)
            masks = data["masks"][idx]
            actions = torch.as_tensor(data["actions"][idx])
            distribution = policy.get_distribution(obs_tensor, action_masks=masks)
            loss = -distribution.log_prob(actions).mean()
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            losses.append(float(loss.detach()))
            logits = distribution.distribution.logits.detach()
            hits += int((logits.argmax(dim=1) == actions).sum())
        history.append({"epoch": epoch + 1, "loss": float(np.mean(losses)), "accuracy": hits / n})
    policy.set_training_mode(False)
    return history
