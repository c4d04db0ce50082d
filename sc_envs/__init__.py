"""sc-envs: spacecraft guidance and control environments built on the dynamics of
E. Sin, "Trajectory Optimization and Control of Small Spacecraft Constellations" (2021).

Importing the package registers every environment id with Gymnasium.
"""

__version__ = "0.1.0"
