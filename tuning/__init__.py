"""Tuning a controller: the settings of a run (`settings`), the searched space (`space`),
the objective (`objective`), the optimisers (`optimizers`) and the loop (`tune`).
Installed as ``mjxbot.tuning``."""
