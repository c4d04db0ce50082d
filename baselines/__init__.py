"""Reference policies and optimisers for sc-envs: the PTR sequential convex programming
engine and its thesis problems, TVLQR tracking, passivity-based control, heuristics."""
