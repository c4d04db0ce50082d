"""Distributed passivity-based formation and station-keeping control (thesis Ch. 6).

* ``law``: the gains (``PassivityGains``, ``THESIS_GAINS``, ``SAMPLED_DATA_GAINS``), their
  scaling to the constellation size (``gains_for_constellation``, derived from (6.20) and the
  thrust bound), the law (6.10), (6.14), (6.34)-(6.36), the storage function (6.26) and its
  rate (6.30);
* ``closed_loop``: the fused continuous-time closed-loop kernels;
* ``sim``: ``simulate_areostationary`` (Sec. 6.5-6.6) and its memory estimate;
* ``table``: the constellation-size x seed table of results/passivity/.

The policies built on the law are in ``baselines.policies.passivity``, the figures (like
Figs. 6.4-6.6) in ``baselines.plots.passivity``.
"""
