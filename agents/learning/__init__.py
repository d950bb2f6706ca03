"""Learned subgoal properties (DESIGN.md section 7): data, network, training, weights."""
