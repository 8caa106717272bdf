"""The real MobileSim in the loop: the report's C++ controller, built against the user's
ARIA, run in MobileSim with any gains, its cycles logged and scored with mjxbot's metrics.

- `tools`: finding ARIA, MobileSim, Xvfb and g++, and building the controller;
- `runner`: MobileSim + controller pairs in parallel, headless, each on its own port;
- `runlog`: the controller's per-cycle log, parsed and turned into mjxbot's metrics;
- `compare`: MobileSim's runs beside mjxbot's prediction for the same maps, starts, gains.
"""
