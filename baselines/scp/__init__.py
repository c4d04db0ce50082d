"""Penalized-Trust-Region sequential convex programming (thesis Sec. 2.3) and its problems."""
