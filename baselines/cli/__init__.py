"""The ``sc-baselines`` command: ``main`` dispatches to one module per command group."""
