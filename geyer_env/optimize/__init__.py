"""Reflex adaptation: Optuna studies that tune the reflex parameters to a walking target.

``geyer-gait optimize`` (:mod:`geyer_env.optimize.study`) runs a study on any Optuna storage with
one of the samplers of :mod:`geyer_env.optimize.samplers` over the parameter space of
:mod:`geyer_env.optimize.space`; ``geyer-gait study-report`` (:mod:`geyer_env.optimize.report`)
draws the thesis' figures and writes a CSV of all trials.
"""
