"""What the subcommands share: their settings read from the parsed arguments, and a
progress bar over a run's cycles."""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Callable, Iterator

from mjxbot import controllers, gains, maps, sim, world
from mjxbot.config import PhysicsConfig
from mjxbot.errors import InputError
from mjxbot.robot import models
from mjxbot.robot.model import RobotModel

PHYSICS_OPTIONS = ("contact_slots",)
OVERFLOW = (f"had more than {world.NEAREST_SOLIDS} solids within the robot's reach; "
            "the exact contact tests took the nearest of them, so a contact may have "
            "been missed")


def physics_config(args: argparse.Namespace) -> PhysicsConfig:
    """The physics options given on the command line (the rest default), validated."""
    physics = PhysicsConfig(**{k: getattr(args, k) for k in PHYSICS_OPTIONS
                               if getattr(args, k) is not None})
    physics.validate()
    return physics


def map_options(args: argparse.Namespace) -> maps.LoadOptions:
    """How the command's maps load (`mjxbot.maps.LoadOptions`), from its flags."""
    return maps.LoadOptions(ros_unknown=getattr(args, "ros_unknown", None) or "wall")


def robot(args: argparse.Namespace) -> RobotModel:
    """The robot ``--robot`` names (default: the PeopleBot-SH)."""
    return models.get(getattr(args, "robot", None) or models.DEFAULT)


def robot_for(args: argparse.Namespace, chosen: gains.GainsFile, controller: str,
              source: str) -> RobotModel:
    """The run's robot, checked against the gains (made for it, unless ``--robot`` says
    otherwise on purpose) and the controller (which needs the sensor it reads)."""
    model = robot(args)
    gains.check_robot(chosen, models.spec_of(model), bool(getattr(args, "robot", None)),
                      source)
    problem = controllers.get(controller).unfit(model)
    if problem:
        raise InputError(problem)
    return model


def sim_config(args: argparse.Namespace, controller: str, start_mode: str,
               model: RobotModel) -> sim.SimConfig:
    return sim.SimConfig(physics=physics_config(args), controller=controller, robot=model,
                         sonar_noise_mm=args.sonar_noise_mm, start_mode=start_mode)


def resolve_gains(args: argparse.Namespace
                  ) -> tuple[gains.GainsFile, str, RobotModel]:
    """The gains given (default: the seed's for the seed controllers, else the chosen
    controller's defaults), the controller that runs them (default: the gains file's) and
    the robot (`robot_for`)."""
    name = args.controller
    spec = args.gains or ("seed" if name in (None, "seed", "fixed") else "defaults")
    chosen = gains.resolve(spec, name)
    name = name or chosen.controller
    gains.check_controller(chosen, name, spec)
    return chosen, name, robot_for(args, chosen, name, spec)


def describe_gains(values: controllers.Params, controller: str) -> str:
    return controllers.get(controller).describe(values)


@contextlib.contextmanager
def cycle_bar(total: int, robots: int, desc: str
              ) -> Iterator[Callable[[int, int, float], None]]:
    """A progress bar over a run's ``total`` cycles, showing the rate in robot-cycles/s;
    yields the `mjxbot.sim.evaluate.Evaluator.run` progress callback that moves it."""
    from tqdm import tqdm

    bar = tqdm(total=total, unit="cycle", desc=desc, file=sys.stderr, dynamic_ncols=True)

    def progress(done: int, _total: int, elapsed: float) -> None:
        bar.set_postfix_str(f"{robots * done / elapsed:.3g} robot-cycles/s", refresh=False)
        bar.update(done - bar.n)

    try:
        yield progress
    finally:
        bar.close()
