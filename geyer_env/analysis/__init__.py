"""Gait analysis of recorded walks, as in a gait lab (issue 4).

* ``conventions``: Geyer angles and torques -> clinical signs (the one place), forward
  kinematics of the planar skeleton.
* ``cycles``: reading a run, heel strikes and toe-offs, cycles, time normalisation (101 points).
* ``metrics``: cycle curves, spatio-temporal metrics, the 23 peak metrics of the thesis.
* ``reference``: human reference data, scores (RMS, r, % within 1 SD), EMG on/off timing.
* ``figures``, ``report``: PNG figures, ``cycles.csv``, ``metrics.json``, ``report.html``.
* ``compare``: two runs, the 23 ageing trends; ``video``: MuJoCo or stick-figure video.
* ``cli``: ``add_subcommands`` / ``run`` for ``geyer-gait analyze | compare | render``.
"""
