"""What the subcommands share: their settings read from the parsed arguments."""

from __future__ import annotations

import argparse

from mjxbot import controllers, gains, sim
from mjxbot.config import PhysicsConfig

PHYSICS_OPTIONS = ("contact_slots",)


def physics_config(args: argparse.Namespace) -> PhysicsConfig:
    """The physics options given on the command line (the rest default), validated."""
    physics = PhysicsConfig(**{k: getattr(args, k) for k in PHYSICS_OPTIONS
                               if getattr(args, k) is not None})
    physics.validate()
    return physics


def sim_config(args: argparse.Namespace, controller: str, start_mode: str) -> sim.SimConfig:
    return sim.SimConfig(physics=physics_config(args), controller=controller,
                         sonar_noise_mm=args.sonar_noise_mm, start_mode=start_mode)


def resolve_gains(args: argparse.Namespace) -> tuple[gains.GainsFile, str]:
    """The gains given (default: the seed's for the seed controllers, else the chosen
    controller's defaults) and the controller that runs them (default: the gains file's)."""
    name = args.controller
    spec = args.gains or ("seed" if name in (None, "seed", "fixed") else "defaults")
    chosen = gains.resolve(spec, name)
    name = name or chosen.controller
    gains.check_controller(chosen, name, spec)
    return chosen, name


def describe_gains(values: controllers.Params, controller: str) -> str:
    return controllers.get(controller).describe(values)
