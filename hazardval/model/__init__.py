"""The paper's model, one module per layer (bottom to top).

- :mod:`~hazardval.model.kernels`: shared scalar numba kernels (counter-based random numbers, entropies, Prelec);
- :mod:`~hazardval.model.validation`: the one-line checks every public function runs first;
- :mod:`~hazardval.model.scenario`: every model setting, as a keyword;
- :mod:`~hazardval.model.world`: hazard structures and seeded worlds;
- :mod:`~hazardval.model.belief`: the noisy binary sensor and the exact Bayes update;
- :mod:`~hazardval.model.information`: entropies, information gains and risks;
- :mod:`~hazardval.model.objectives`: the valuation layer, a registry of objectives;
- :mod:`~hazardval.model.planner`: the exact finite-horizon planner;
- :mod:`~hazardval.model.execution`: failure-truncated execution and the run metrics.
"""
