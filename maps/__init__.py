"""mjxbot's built-in maps (installed as the package ``mjxbot.builtin_maps``)."""
