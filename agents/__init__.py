"""Planner agents for mrlsp-env (known-map, optimistic, LSA-LSP, MR-LSP, RL)."""
