"""Tuning: optimisers, objective, gains files, checkpoints, resume, export.

The simulated tunes here use one map, two robots per candidate and 6 gain sets per
generation, and the final comparison 2 gain sets x 6 robots: both batches have 12
robots, so the whole file compiles the rollout once.
"""

import dataclasses
import errno
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import optax
import pytest
from interrupts import MJXBOT_WITH_CTRL_C
from mjxbot.tuning import objective, optimizers, space
from project_scripts import load_script
from toolcheck import program_or_skip

from mjxbot import cli, controllers, files, gains, stats
from mjxbot.cli import flags as cli_flags
from mjxbot.cli import tables
from mjxbot.cli.flags import name_flags
from mjxbot.errors import InputError, SettingError

TINY = ["--maps", "map2", "--robots", "2", "--population", "4", "--seconds", "12",
        "--eval-robots", "6", "--eval-seconds", "20", "--eval-time", "0", "--scale", "cpu"]


# --- optimisers on a problem with a known answer --------------------------------------------

OPTIMUM = np.array([0.7, 0.2, 0.4, 0.6])


def bowl(x):
    return ((np.asarray(x) - OPTIMUM) ** 2 * [1.0, 0.5, 2.0, 0.3]).sum(axis=-1)


@pytest.mark.parametrize("optimizer", [optimizers.EvolutionStrategy(pairs=8),
                                       optimizers.CMAES(population=12)])
def test_optimisers_find_the_bottom_of_a_bowl(optimizer):
    state = optimizer.init(np.full(4, 0.2))
    start = bowl(optimizer.estimate(state))
    for generation in range(60):
        x = optimizer.ask(np.random.default_rng([0, generation]), state)
        assert x.min() >= 0.0 and x.max() <= 1.0  # bounds keep gains physical
        state = optimizer.tell(x, bowl(x), state)
        # every generation goes through JSON, as a checkpoint does
        state = optimizer.load(json.loads(json.dumps(optimizer.dump(state))))
    assert bowl(optimizer.estimate(state)) < 0.02 * start
    assert np.abs(optimizer.estimate(state) - OPTIMUM).max() < 0.1


@pytest.mark.parametrize("optimizer", [optimizers.EvolutionStrategy(pairs=2),
                                       optimizers.CMAES(population=4),
                                       optimizers.GridSearch(size=3)])
def test_a_state_read_back_from_json_continues_bit_for_bit(optimizer):
    live = optimizer.init(np.full(4, 0.3))
    for generation in range(3):
        x = optimizer.ask(np.random.default_rng(generation), live)
        live = optimizer.tell(x, bowl(x), live)
    loaded = optimizer.load(json.loads(json.dumps(optimizer.dump(live))))

    def next_state(state):
        x = optimizer.ask(np.random.default_rng(9), state)
        return optimizer.dump(optimizer.tell(x, bowl(x), state))

    assert next_state(live) == next_state(loaded)


def test_grid_zooms_in_on_the_best_point():
    grid = optimizers.GridSearch(size=9)
    state = grid.init(np.array([0.0, 0.2, 0.0, 0.6]))
    for generation in range(4):
        x = grid.ask(np.random.default_rng(generation), state)
        assert len(x) == 81 and (x[:, 1] == 0.2).all()  # I and clamp held
        state = grid.tell(x, bowl(x), state)
    assert abs(grid.estimate(state)[0] - 0.7) < 0.02
    assert abs(grid.estimate(state)[2] - 0.4) < 0.02


def test_failed_candidates_rank_last_and_do_not_break_the_step():
    es = optimizers.EvolutionStrategy(pairs=4)
    state = es.init(np.full(4, 0.5))
    x = es.ask(np.random.default_rng(0), state)
    fitness = bowl(x)
    fitness[[1, 5]] = objective.WORST
    ranks = optimizers.centred_ranks(fitness)
    assert ranks[[1, 5]].min() > np.delete(ranks, [1, 5]).max()
    state = es.tell(x, fitness, state)
    assert np.isfinite(state.mean).all()


def test_es_takes_the_shaping_and_transform_passed_and_records_its_settings_only():
    told = []

    def shaping(fitness):
        told.append(len(fitness))
        return optimizers.centred_ranks(fitness)

    es = optimizers.EvolutionStrategy(pairs=2, shaping=shaping, transform=optax.sgd(0.1))
    state = es.init(np.full(4, 0.5))
    x = es.ask(np.random.default_rng(0), state)
    after = es.tell(x, bowl(x), state)
    grad = optimizers.centred_ranks(bowl(x)) @ ((x - 0.5) / es.sigma) / (4 * es.sigma)
    np.testing.assert_allclose(after.mean, np.clip(0.5 - 0.1 * grad, 0, 1))  # plain SGD
    assert told == [4]
    again = es.load(json.loads(json.dumps(es.dump(after))))
    np.testing.assert_array_equal(again.mean, after.mean)
    assert es.settings() == optimizers.EvolutionStrategy(pairs=2).settings() == {
        "pairs": 2, "sigma": 0.08, "sigma_decay": 0.97, "sigma_min": 0.02,
        "learning_rate": 0.05, "name": "es", "dim": 4}


def test_search_space_round_trip_and_bounds():
    seed_space = space.Space(controllers.SEED)
    assert seed_space.names == ("p", "i", "d", "i_max")
    g = {"p": 0.3, "i": 0.002, "d": 4.0, "i_min": -250.0, "i_max": 250.0}
    back = space.as_list(seed_space.decode(seed_space.encode(g), controllers.SEED_GAINS))[0]
    for name, value in g.items():
        assert back[name] == pytest.approx(value, rel=1e-9)
    low = seed_space.decode(np.zeros(4), g)
    high = seed_space.decode(np.full(4, 2.0), g)  # outside [0, 1]: clipped to the bounds
    assert float(low["p"][0]) == pytest.approx(1e-3)
    assert float(high["d"][0]) == pytest.approx(30.0)
    assert float(high["i_min"][0]) == -float(high["i_max"][0])  # the clamp is symmetric


def test_search_space_linear_scales_and_held_parameters():
    robust = space.Space(controllers.get("robust"))
    assert "backoff_speed_mm_s" not in robust.names  # declared as not tuned
    start = controllers.get("robust").defaults() | {"backoff_speed_mm_s": 123.0}
    mid = space.as_list(robust.decode(np.full(robust.dim, 0.5), start))[0]
    smoothing = controllers.get("robust").parameter("smoothing").search
    assert mid["smoothing"] == pytest.approx(sum(smoothing) / 2)  # linear: the middle
    p_low, p_high = controllers.get("robust").parameter("p").search
    assert mid["p"] == pytest.approx(np.sqrt(p_low * p_high))  # log: the geometric middle
    assert mid["backoff_speed_mm_s"] == 123.0  # held at the start value


# --- the objective ----------------------------------------------------------------------------

def per_robot(candidates=3, maps=2, robots=4):
    """Metrics shaped as `Evaluator.run` returns them: (candidate, map, robot)."""
    shape = (candidates, maps, robots)
    return {"rmse_mm": np.full(shape, 50.0), "settled_rmse_mm": np.full(shape, 20.0),
            "follow_fraction": np.full(shape, 0.8), "collisions": np.zeros(shape),
            "stuck": np.zeros(shape), "trapped": np.zeros(shape),
            "min_clearance_mm": np.full(shape, 150.0),
            "failure": np.zeros(shape, int), "heading_rate_rms_deg_s": np.full(shape, 5.0)}


def test_objective_terms():
    data = per_robot()
    data["collisions"][1, 0, 0] = 2  # two stalls on one of eight robots
    data["stuck"][1, 1, 3] = 1  # and one of them stuck
    data["min_clearance_mm"][1, 1, 1] = 40.0
    data["follow_fraction"][2, 0] = 0.5  # map 0: well under 0.9 x the reference's 0.8
    data["rmse_mm"][2, 1, 3] = np.nan  # a robot that never followed: no error, no zero
    data["rmse_mm"][2, 1, :3] = 80.0
    scores = objective.score(data, reference=0)
    assert scores["objective"][0] == pytest.approx(50.0)
    assert scores["collision"][1] == pytest.approx(200.0 * 2 / 8)
    assert scores["stuck"][1] == pytest.approx(2000.0 / 8)
    assert scores["clearance"][1] == pytest.approx(2.0 * 60 / 8)
    # the coverage shortfall of map 0, averaged over the two maps
    assert scores["coverage"][2] == pytest.approx(10.0 * 100 * (0.72 - 0.5) / 2)
    assert scores["error"][2] == pytest.approx((50.0 + 80.0) / 2)  # the NaN left out
    both = objective.score(data, 0, "rmse_mm+settled_rmse_mm")
    assert both["error"][0] == pytest.approx(70.0)


def test_a_trapped_robot_costs_what_a_stuck_one_does():
    data = per_robot()
    data["stuck"][1, 1, 3] = 1
    data["trapped"][2, 1, 3] = 1
    data["stuck"][2, 0, 0] = data["trapped"][2, 0, 0] = 1  # both: still one failed run
    scores = objective.score(data, reference=0)
    assert scores["stuck_robots"].tolist() == [0, 1, 2]
    assert scores["stuck"][2] == pytest.approx(2 * scores["stuck"][1]) == pytest.approx(
        2 * 2000.0 / 8)


def test_relative_error_weighs_each_map_against_the_reference():
    data = per_robot()
    data["rmse_mm"][:, 1] = 500.0  # map 1 is ten times harder for every candidate
    data["rmse_mm"][1, 0] = 25.0  # candidate 1 halves the error on map 0 only
    data["rmse_mm"][2, 1] = 250.0  # candidate 2 halves it on map 1 only
    pooled = objective.score(data, 0)
    relative = objective.score(data, 0, relative=True)
    assert relative["error"][0] == pytest.approx(100.0)  # the reference: 100 per metric
    # in mm, halving the hard map wins; relative to the reference, both count the same
    assert pooled["error"][2] < pooled["error"][1]
    assert relative["error"][1] == pytest.approx(relative["error"][2]) == pytest.approx(75)


def test_failed_or_non_finite_candidates_get_the_worst_objective():
    data = per_robot()
    data["failure"][0, 1, 2] = 1
    data["rmse_mm"][1] = np.nan  # no robot of candidate 1 followed a wall
    scores = objective.score(data, reference=2)
    assert scores["objective"][0] == objective.WORST
    assert scores["objective"][1] == objective.WORST
    assert scores["objective"][2] < objective.WORST


# --- a whole (tiny) tune ------------------------------------------------------------------------

@pytest.fixture(scope="module")
def tuned(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tune")
    out = folder / "gains.json"
    code = cli.main(["tune", *TINY, "--generations", "3", "--seed", "5", "--out", str(out)])
    assert code == 0
    return out


def test_tune_writes_a_complete_gains_file(tuned):
    record = json.loads(tuned.read_text())
    assert record["schema"] == gains.SCHEMA and record["schema_version"] == 3
    assert record["robot"] == "peoplebot-sh" == record["tuning"]["robot"]
    for field in ("gains", "units", "setpoint_mm", "control_period_ms", "fsm", "tuning",
                  "evaluation", "software", "device", "created", "command"):
        assert field in record, field
    assert record["command"].startswith("mjxbot tune")
    assert record["setpoint_mm"] == 500 and record["control_period_ms"] == 100
    assert len(record["tuning"]["history"]) == 3
    evaluation = record["evaluation"]["maps"]["map2"]
    for label in ("seed_gains", "tuned"):
        assert evaluation[label]["robots"] == 6
    fresh = record["evaluation"]["seed"]
    assert fresh not in record["tuning"]["generation_seeds"]
    assert tuned.with_suffix(".png").stat().st_size > 10_000  # the learning curve
    assert (tuned.parent / "gains.checkpoint.json").exists()
    assert record["verification"] == {"verified": False, "how": "not verified in MobileSim "
                                      "(mjxbot tune ran without --verify)"}


def test_gains_file_round_trips_and_drives_replay_and_eval(tuned, capsys):
    loaded = gains.load(tuned)
    record = json.loads(tuned.read_text())
    assert loaded.gains == record["gains"]
    assert loaded.controller == "seed"
    assert cli.main(["replay", "--map", "map2", "--gains", str(tuned), "--seconds", "2"]) == 0
    printed = capsys.readouterr().out
    assert f"P={loaded.gains['p']:.4g}" in printed


def test_tuning_gives_the_same_gains_for_the_same_command_and_seed(tuned, tmp_path):
    again = tmp_path / "again.json"
    assert cli.main(["tune", *TINY, "--generations", "3", "--seed", "5",
                     "--out", str(again)]) == 0
    assert json.loads(again.read_text())["gains"] == json.loads(tuned.read_text())["gains"]
    other = tmp_path / "other.json"
    assert cli.main(["tune", *TINY, "--generations", "3", "--seed", "6",
                     "--out", str(other)]) == 0
    assert json.loads(other.read_text())["gains"] != json.loads(tuned.read_text())["gains"]


def test_the_answer_averages_the_estimates_of_the_last_third(tuned, tmp_path):
    record = json.loads(tuned.read_text())
    assert record["tuning"]["answer"]["averaged_generations"] == []  # 3: the final alone
    assert record["gains"] == record["tuning"]["answer"]["final_estimate"]
    out = tmp_path / "four.json"
    assert cli.main(["tune", *TINY, "--generations", "4", "--seed", "5",
                     "--out", str(out)]) == 0
    record = json.loads(out.read_text())
    answer = record["tuning"]["answer"]
    assert answer["averaged_generations"] == [3] and "generations 3-3" in answer["rule"]
    searched = space.Space(controllers.get("seed"))
    points = [searched.encode(record["tuning"]["history"][3]["estimate_gains"]),
              searched.encode(answer["final_estimate"])]
    expected = space.as_list(searched.decode(np.mean(points, axis=0)[None],
                                             controllers.SEED_GAINS))[0]
    assert record["gains"] == pytest.approx(expected, rel=1e-6)
    assert record["gains"] != answer["final_estimate"]


def test_each_generation_scores_the_seed_gains_beside_the_candidates(tuned):
    history = json.loads(tuned.read_text())["tuning"]["history"]
    for record in history:
        # Relative error: the seed gains' error is 100 per error metric on their own seeds
        # (three by default), their objective that plus their penalties.
        assert record["reference_error"] == pytest.approx(300.0, rel=1e-9)
        assert record["reference"] >= record["reference_error"]
        assert record["failed_candidates"] == 0  # no candidate's robot failed numerically
    assert len({record["seed"] for record in history}) == len(history)


def test_resume_continues_without_losing_generations(tuned, tmp_path):
    """Two generations, then resumed to three: the same gains as three in one go."""
    first = tmp_path / "first.json"
    assert cli.main(["tune", *TINY, "--generations", "2", "--seed", "5",
                     "--out", str(first)]) == 0
    checkpoint = tmp_path / "first.checkpoint.json"
    saved = json.loads(checkpoint.read_text())
    uninterrupted = json.loads((tuned.parent / "gains.checkpoint.json").read_text())
    assert saved["completed"] == 2
    assert [h["best"] for h in saved["history"]] == [
        h["best"] for h in uninterrupted["history"][:2]]
    assert cli.main(["tune", "--resume", str(checkpoint), "--generations", "3"]) == 0
    resumed = json.loads(first.read_text())  # written where the checkpoint's run wrote
    assert resumed["gains"] == json.loads(tuned.read_text())["gains"]
    assert len(resumed["tuning"]["history"]) == 3
    assert resumed["command"].endswith(f"--out {first}")  # the run's own command ...
    assert resumed["resumed_with"] == [f"mjxbot tune --resume {checkpoint} --generations 3"]


@pytest.mark.parametrize("text, words", [
    ('{"schema": "mjxbot-tune-checkpoint", "schema_version": 2, "settings": {', ["line 1",
                                                                             "JSON"]),
    ('{"schema": "mjxbot-gains"}', ["not an mjxbot tuning checkpoint"]),
    ('{"schema": "mjxbot-tune-checkpoint", "schema_version": 9}', ["schema_version 9"]),
    ('{"schema": "mjxbot-tune-checkpoint", "schema_version": 2, "settings": {}}',
     ["damaged checkpoint"]),
])
def test_broken_checkpoints_are_refused_in_one_line(tmp_path, capsys, text, words):
    path = tmp_path / "broken.checkpoint.json"
    path.write_text(text)
    assert cli.main(["tune", "--resume", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err
    for word in words:
        assert word in err.replace(":1:", " line 1 "), err


def test_resume_refuses_changed_settings(tuned, capsys):
    checkpoint = tuned.parent / "gains.checkpoint.json"
    code = cli.main(["tune", "--resume", str(checkpoint), "--robots", "7"])
    assert code == 2
    err = capsys.readouterr().err
    assert "--robots 7: 7 differs from the checkpoint's 2" in err


@pytest.mark.parametrize("flag, value", [("--error-scale", "mm"), ("--start-gains", "GAINS")])
def test_resume_names_the_real_flag_of_a_changed_setting(tuned, capsys, flag, value):
    checkpoint = tuned.parent / "gains.checkpoint.json"
    value = str(tuned) if value == "GAINS" else value  # the tuned gains: not the start
    assert cli.main(["tune", "--resume", str(checkpoint), flag, value]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"mjxbot tune: error: {flag} {value}: ") and err.count("\n") == 1


def test_every_setting_has_the_flag_the_tune_command_takes(capsys):
    """The table errors are named by covers every setting, and names flags that exist."""
    with pytest.raises(SystemExit):
        cli.main(["tune", "--help"])
    flags = set(re.findall(r"(--[a-z0-9-]+)", capsys.readouterr().out))
    args = cli.build_parser().parse_args(["tune"])
    from mjxbot.tuning import settings

    from mjxbot.cli import tune as command

    keys = set(command.given(args)) | {"maps", "start", "relative_error"}
    fields = {f.name for f in dataclasses.fields(settings.TuneSettings)} - {
        "weights", "physics"}
    assert fields <= keys
    for key in keys:
        assert cli_flags.SETTING_FLAGS[key] in flags, key


def test_settings_are_checked_before_the_first_generation(tmp_path, capsys):
    out = tmp_path / "x.json"
    began = time.perf_counter()
    assert cli.main(["tune", *TINY, "--eval-seconds", "0.05", "--out", str(out)]) == 2
    assert time.perf_counter() - began < 5  # refused before anything compiled
    err = capsys.readouterr().err
    assert err.startswith("mjxbot tune: error: --eval-seconds 0.05: ") and err.count("\n") == 1
    assert not out.exists() and not (tmp_path / "x.checkpoint.json").exists()


def test_a_resumed_run_may_change_how_it_is_evaluated(tuned, tmp_path):
    """The finished 3-generation run, resumed with a shorter final comparison."""
    copy = tmp_path / "gains.checkpoint.json"
    shutil.copy(tuned.parent / "gains.checkpoint.json", copy)
    data = json.loads(copy.read_text())
    data["outputs"] = {"out": str(tmp_path / "gains.json"), "plot": str(tmp_path / "g.png")}
    copy.write_text(json.dumps(data))
    assert cli.main(["tune", "--resume", str(copy), "--eval-seconds", "10"]) == 0
    record = json.loads((tmp_path / "gains.json").read_text())
    assert record["evaluation"]["seconds"] == 10
    assert record["gains"] == json.loads(tuned.read_text())["gains"]


def test_the_final_comparison_adds_chunks_until_its_interval_is_narrow(tuned, tmp_path):
    """Resumed with a time cap that allows more chunks: robots are added on fresh seeds
    until the target or the cap stops it, and the gains file says which."""
    copy = tmp_path / "gains.checkpoint.json"
    shutil.copy(tuned.parent / "gains.checkpoint.json", copy)
    data = json.loads(copy.read_text())
    data["outputs"] = {"out": str(tmp_path / "gains.json"), "plot": str(tmp_path / "g.png")}
    copy.write_text(json.dumps(data))
    assert cli.main(["tune", "--resume", str(copy), "--eval-seconds", "10",
                     "--eval-time", "10", "--eval-target", "0.3"]) == 0
    evaluation = json.loads((tmp_path / "gains.json").read_text())["evaluation"]
    sized, width = evaluation["sized_by"], evaluation["objective"]["half_width"]
    if sized["stopped_by"] == "target":
        assert width <= 0.3
    else:
        assert sized["stopped_by"] == "time" and evaluation["chunks"] >= 2 and width > 0.3
    assert evaluation["robots_per_map"] == 6 * evaluation["chunks"]
    assert len(set(evaluation["seeds"])) == evaluation["chunks"]
    ratio = evaluation["objective"]["ratio"]
    assert ratio["low"] <= ratio["ratio"] <= ratio["high"]
    assert ratio["ratio"] == pytest.approx(evaluation["objective"]["tuned"]
                                           / evaluation["objective"]["seed_gains"])
    rmse = evaluation["maps"]["map2"]["ratios"]["rmse_mm"]
    for kind in ("mean", "median", "moving_mean"):
        assert rmse[kind]["low"] <= rmse[kind]["ratio"] <= rmse[kind]["high"]
    assert evaluation["maps"]["map2"]["tuned"]["stuck_rate"]["n"] == 6 * evaluation["chunks"]
    single = json.loads(tuned.read_text())["evaluation"]
    assert single["chunks"] == 1 and single["sized_by"]["stopped_by"] in ("time", "target")


def test_a_second_tune_does_not_overwrite_a_checkpoint(tuned, capsys):
    code = cli.main(["tune", *TINY, "--out", str(tuned)])
    assert code == 2
    assert "--resume" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "term"])
def test_interrupt_keeps_finished_generations_and_resume_finishes(tmp_path, stop):
    """Interrupt a real tune after a checkpoint, then resume it."""
    out = tmp_path / "g.json"
    checkpoint = tmp_path / "g.checkpoint.json"
    args = [*MJXBOT_WITH_CTRL_C, "tune", *TINY, "--generations", "40", "--seed", "5", "--out",
            str(out)]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env={**os.environ, "PYTHONUNBUFFERED": "1"})
    deadline = time.time() + 400
    while time.time() < deadline and proc.poll() is None:
        if checkpoint.exists() and json.loads(checkpoint.read_text())["completed"] >= 2:
            break
        time.sleep(0.2)
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(stop)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "--resume" in err
    done = json.loads(checkpoint.read_text())["completed"]
    assert 2 <= done < 40 and not out.exists()
    resumed = subprocess.run([sys.executable, "-m", "mjxbot.cli", "tune", "--resume",
                              str(checkpoint), "--generations", str(done + 1)],
                             capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    history = json.loads(checkpoint.read_text())["history"]
    assert [h["generation"] for h in history] == list(range(done + 1))
    assert out.exists()


# --- bad gains files ------------------------------------------------------------------------------

GOOD = {"schema": "mjxbot-gains", "schema_version": 1, "controller": "seed",
        "gains": {"p": 0.1, "i": 0.0, "d": 2.0, "i_min": -10.0, "i_max": 10.0}}


@pytest.mark.parametrize("change, words", [
    ({"schema": "something"}, ["schema"]),
    ({"schema_version": 9}, ["schema_version 9"]),
    ({"schema_version": 3}, ["'robot'"]),  # version 3 names its robot
    ({"schema_version": 3, "robot": 5}, ["'robot'"]),
    ({"controller": "magic"}, ["controller"]),
    ({"gains": None}, ["gains"]),
    ({"gains": {"p": 0.1, "i": 0.0, "d": 2.0, "i_min": 0.0}}, ["gains.i_max", "missing"]),
    ({"gains": dict(GOOD["gains"], p="fast")}, ["gains.p", "number"]),
    ({"gains": dict(GOOD["gains"], d=True)}, ["gains.d", "number"]),
    ({"gains": dict(GOOD["gains"], p=math.nan)}, ["gains.p", "not finite"]),
    ({"gains": dict(GOOD["gains"], d=math.inf)}, ["gains.d", "not finite"]),
    ({"gains": dict(GOOD["gains"], p=-0.5)}, ["gains.p", "outside"]),
    ({"gains": dict(GOOD["gains"], i_min=5.0, i_max=-5.0)}, ["i_min"]),
])
def test_bad_gains_files_are_rejected_with_the_field_named(tmp_path, change, words):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps({**GOOD, **change}))
    with pytest.raises(gains.InputError) as err:
        gains.load(path)
    message = str(err.value)
    assert message.startswith(str(path)) and "\n" not in message
    for word in words:
        assert word in message, message


def test_gains_file_that_is_not_json_names_the_line(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{\n  "schema": "mjxbot-gains",\n  "gains": {,\n}')
    with pytest.raises(gains.InputError, match=r"broken.json:3: not valid JSON"):
        gains.load(path)


def test_unknown_fields_are_warned_about(tmp_path):
    path = tmp_path / "extra.json"
    path.write_text(json.dumps({**GOOD, "colour": "red",
                                "gains": dict(GOOD["gains"], q=1)}))
    with pytest.warns(UserWarning, match="colour.*gains.q"):
        loaded = gains.load(path)
    assert loaded.gains["p"] == 0.1


def test_cli_rejects_a_bad_gains_file_in_one_line(tmp_path):
    path = tmp_path / "nan.json"
    path.write_text(json.dumps({**GOOD, "gains": dict(GOOD["gains"], p=math.nan)}))
    result = subprocess.run([sys.executable, "-m", "mjxbot.cli", "replay", "--map", "map1",
                             "--gains", str(path)], capture_output=True, text=True)
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and "gains.p" in result.stderr


# --- export ---------------------------------------------------------------------------------------

@pytest.fixture
def gxx() -> Path:
    return program_or_skip("g++", "the exported header cannot be compiled")


def test_aria_header_compiles_and_carries_the_gains(gxx, tuned, tmp_path):
    header = tmp_path / "tuned_gains.h"
    assert cli.main(["export", "--gains", str(tuned), "--format", "aria-header",
                     "--out", str(header)]) == 0
    program = tmp_path / "check.cpp"
    program.write_text(
        '#include <cstdio>\ndouble pGain, iGain, dGain, iMin, iMax;\n'
        f'#include "{header}"\n'
        'int main() { mjxbotApplyTunedGains();\n'
        '  std::printf("%.17g %.17g %.17g %.17g %.17g\\n", pGain, iGain, dGain, iMin, iMax);'
        ' }\n')
    subprocess.run([gxx, "-Wall", "-Werror", "-o", str(tmp_path / "check"),
                    str(program)], check=True)
    printed = subprocess.run([str(tmp_path / "check")], capture_output=True, text=True,
                             check=True).stdout.split()
    expected = gains.load(tuned).gains
    assert [float(v) for v in printed] == [expected[k] for k in ("p", "i", "d", "i_min", "i_max")]


def test_atomic_writes_replace_whole_files_with_the_usual_permissions(tmp_path):
    path = tmp_path / "out" / "g.json"
    files.write_json_atomic(path, {"a": 1})
    files.write_json_atomic(path, {"b": 2})
    assert json.loads(path.read_text()) == {"b": 2}
    assert [p.name for p in path.parent.iterdir()] == ["g.json"]  # no temporary left
    mask = os.umask(0o022)
    try:
        files.write_atomic(path, b"x")
    finally:
        os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o644


class _FullDisk:
    """A file on a full disk: every write fails with ENOSPC."""

    def __init__(self, f):
        self._f = f

    def write(self, data):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    def __getattr__(self, name):
        return getattr(self._f, name)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._f.close()


@pytest.fixture
def fault(request, monkeypatch):
    """``fault(folder)``: nothing can be written under ``folder`` any more, as on a full
    disk (each write fails with ENOSPC) or in a read-only folder (made so by chmod, or,
    for root, whom chmod does not stop, by refusing to create files there with EACCES).
    Returns what lifts it; ``fault.reason`` is the error's text."""
    undo = []

    def under(folder: Path, path) -> bool:
        return Path(path).resolve().is_relative_to(folder.resolve())

    def lift():
        while undo:
            undo.pop()()

    def apply(folder: Path):
        if request.param == "full":
            real_fdopen = os.fdopen

            def fdopen(fd, *args, **kwargs):
                f = real_fdopen(fd, *args, **kwargs)
                return _FullDisk(f) if under(folder, os.readlink(f"/proc/self/fd/{fd}")) else f

            monkeypatch.setattr(os, "fdopen", fdopen)
        elif os.geteuid() != 0:
            folder.chmod(0o555)
            undo.append(lambda: folder.chmod(0o755))
        else:
            real_mkstemp = tempfile.mkstemp

            def mkstemp(*args, dir=None, **kwargs):
                if dir is not None and under(folder, dir):
                    raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), dir)
                return real_mkstemp(*args, dir=dir, **kwargs)

            monkeypatch.setattr(tempfile, "mkstemp", mkstemp)
        undo.append(monkeypatch.undo)
        return lift

    apply.reason = os.strerror(errno.ENOSPC if request.param == "full" else errno.EACCES)
    yield apply
    lift()


@pytest.mark.parametrize("fault", ["full", "read-only"], indirect=True)
def test_a_write_that_fails_is_one_line_and_keeps_the_file_it_would_replace(tmp_path, fault):
    path = tmp_path / "g.json"
    files.write_json_atomic(path, {"old": 1})
    fault(tmp_path)
    for write in (lambda: files.write_json_atomic(path, {"new": 2}),
                  lambda: files.write_atomic(path, b"x" * 10**6)):
        with pytest.raises(InputError) as refused:
            write()
        assert str(refused.value) == f"{path}: cannot write: {fault.reason}"
    assert json.loads(path.read_text()) == {"old": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["g.json"]  # no temporary left


@pytest.mark.parametrize("fault", ["full", "read-only"], indirect=True)
def test_a_tune_that_cannot_write_stops_in_one_line_and_loses_nothing(tuned, tmp_path, fault,
                                                                       capsys):
    """A resumed tune whose folder fills up (or turns read-only): one line, exit 2, the
    gains file and checkpoint as they were; once it can write again, it resumes."""
    out, checkpoint = tmp_path / "gains.json", tmp_path / "gains.checkpoint.json"
    shutil.copy(tuned, out)
    data = json.loads((tuned.parent / "gains.checkpoint.json").read_text())
    data["outputs"] = {"out": str(out), "plot": str(tmp_path / "gains.png")}
    checkpoint.write_text(json.dumps(data))
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    lift = fault(tmp_path)
    capsys.readouterr()
    assert cli.main(["tune", "--resume", str(checkpoint), "--generations", "4"]) == 2
    err = capsys.readouterr().err
    said = [line for line in err.splitlines() if line.startswith("mjxbot")]  # not the bar
    assert said == [f"mjxbot tune: error: {checkpoint}: cannot write: {fault.reason}"], err
    assert "Traceback" not in err
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before
    lift()
    assert cli.main(["tune", "--resume", str(checkpoint), "--generations", "4"]) == 0
    assert len(json.loads(out.read_text())["tuning"]["history"]) == 4


# --- the gain sweep -----------------------------------------------------------------------

def test_sweep_ranks_by_the_objective_and_writes_the_best_as_a_gains_file(tmp_path):
    sweep = load_script("sweep_gains")
    out, table = tmp_path / "best.json", tmp_path / "sweep.json"
    shipped = os.path.join(os.path.dirname(__file__), "..", "results", "seed-controller.json")
    # the seed, two candidates and the shipped gains x map2 x 3 robots: the 12-robot batch
    # of this file
    assert sweep.main(["--maps", "map2", "--robots", "3", "--seconds", "20", "--p", "0.1",
                       "--d", "1,3", "--i", "", "--clamp", "", "--include", shipped,
                       "--json", str(table), "--out", str(out)]) == 0
    written = json.loads(table.read_text())
    ranked = written["ranked"]
    assert len(ranked) == 2 and ranked[0]["objective"] <= ranked[1]["objective"]
    [included] = written["included"]
    assert included["row"]["gains"]["p"] == pytest.approx(gains.load(shipped).gains["p"])
    tune = included["measures"]["tune objective"]
    assert tune["value"] == included["row"]["tune_objective"]
    assert tune["best"] == min(r["tune_objective"] for r in ranked)
    best = gains.load(out)
    assert best.gains["p"] == pytest.approx(0.1) and best.gains["d"] == ranked[0]["gains"]["d"]
    assert best.record["tuning"]["method"] == "sweep"


def test_tune_table_shows_each_ratio_with_its_interval():
    from mjxbot import stats
    from mjxbot.cli import tables

    rng = np.random.default_rng(0)
    seed_rmse = rng.lognormal(3.5, 0.5, 40)
    pair = {"rmse_mm": np.stack([seed_rmse, 0.25 * seed_rmse]),
            "stuck": np.zeros((2, 40), bool), "failure": np.zeros((2, 40), int)}
    summary = stats.pair_summary(pair)
    entry = {label: {"robots": 40, "min_clearance_mm": {"min": 5.0}} | summary[label]
             for label in ("seed_gains", "tuned")}
    entry["ratios"] = summary["ratios"]
    comparison = {"robots_per_map": 40, "chunks": 5, "seconds": 600.0,
                  "objective": {"seed_gains": 300.0, "tuned": 75.0,
                                "ratio": summary["ratios"]["rmse_mm"]["moving_mean"],
                                "half_width": 0.0},
                  "sized_by": {"reason": "the target"}, "maps": {"map1": entry}}
    text = tables.tune_table(comparison)
    assert "ratio 0.25 [0.25, 0.25] (+-0 %)" in text
    row = next(line for line in text.splitlines() if line.strip().startswith("rmse mm"))
    assert row.count("0.25 [0.25, 0.25]") == 2  # medians, never-stuck means
    # The means' interval also carries the stuck rate none of these 40 robots showed.
    mean = summary["ratios"]["rmse_mm"]["mean"]
    assert mean.low < 0.25 < mean.high and mean.half_width() > 0.05
    assert "0 of 40 (0.0 %, 0.0-8.8 %)" in text
    assert "note: 0 of these robots got stuck" in text  # 40 robots a map can miss a wedge
    assert "note:" not in tables.tune_table(comparison | {"robots_per_map": 256})


def test_verify_without_mobilesim_says_so_in_one_line_and_still_writes_the_gains(
        tmp_path, capsys):
    out = tmp_path / "g.json"
    code = cli.main(["tune", *TINY, "--generations", "1", "--out", str(out), "--verify",
                     "--aria", str(tmp_path / "no-aria")])
    assert code == 0
    lines = [line for line in capsys.readouterr().err.splitlines()
             if line.startswith("mjxbot tune:")]
    assert len(lines) == 1 and "--verify skipped" in lines[0] and "--aria" in lines[0]
    record = gains.load(out).record
    assert record["verification"]["verified"] is False
    assert "no ARIA there" in record["verification"]["how"]
    assert record["evaluation"]["objective"]["ratio"]["ratio"] is not None


def test_verify_says_where_no_mobilesim_run_got_stuck():
    def entry(k):
        sides = {"seed_gains": stats.stuck_rate(np.arange(6) < k),
                 "tuned": stats.stuck_rate(np.zeros(6, bool))}
        return {"ratios": {}, "stuck": {"mobilesim": sides, "mjxbot": None}, "mobilesim": None}

    record = {"verified": True, "how": "two maps", "maps": {"map1": entry(0), "map2": entry(1)}}
    lines = tables.verification_lines(record)
    assert "map2    stuck runs            seed 1 of 6, tuned 0 of 6" in lines
    assert lines[-1].startswith("note: no MobileSim run got stuck on map1.")
    record["maps"]["map1"] = entry(2)
    assert not tables.verification_lines(record)[-1].startswith("note:")


@pytest.mark.slow
def test_verify_live_runs_both_gain_sets_in_mobilesim(tmp_path):
    from mjxbot.errors import InputError
    from mjxbot.mobilesim import tools

    try:
        tools.find()
    except InputError as err:
        pytest.skip(f"no MobileSim here ({name_flags(str(err))})")
    out = tmp_path / "g.json"
    assert cli.main(["tune", *TINY, "--generations", "1", "--out", str(out), "--verify",
                     "--verify-seconds", "30", "--verify-starts", "2",
                     "--verify-repeats", "2"]) == 0
    verification = gains.load(out).record["verification"]
    assert verification["verified"] is True and "MobileSim" in verification["how"]
    entry = verification["maps"]["map2"]
    assert entry["pairs"] == 4 and len(verification["starts"]["map2"]) == 2
    assert verification["repeats_per_start"] == 2
    assert entry["stuck"]["mobilesim"]["tuned"]["n"] == 4
    rmse = entry["ratios"]["rmse_mm"]
    assert rmse["mobilesim"]["ratio"] > 0 and rmse["mjxbot"]["ratio"] > 0
    rerun = rmse["mobilesim"]["rerun"]
    assert rerun["low"] <= rmse["mobilesim"]["low"] and rerun["high"] > rmse["mobilesim"]["high"]
    logs = sorted(p.name for p in (tmp_path / "g-mobilesim" / "seed").glob("*.log"))
    assert logs == ["map2-s0-r0.log", "map2-s0-r1.log", "map2-s1-r0.log", "map2-s1-r1.log"]


def test_the_objective_interval_carries_the_stuck_penalty_where_no_robot_got_stuck():
    rng = np.random.default_rng(0)
    shape = (2, 3, 8)
    data = {name: rng.random(shape) * 50 + 10 for name in objective.error_terms(
        "rmse_mm+settled_rmse_mm+seed_rmse_mm")}
    data |= {"failure": np.zeros(shape, int), "stuck": np.zeros(shape, bool),
             "trapped": np.zeros(shape, bool),
             "follow_fraction": np.full(shape, 0.8), "collisions": np.zeros(shape),
             "min_clearance_mm": np.full(shape, 200.0),
             "heading_rate_rms_deg_s": np.zeros(shape)}
    interval = objective.ratio_interval(data, "rmse_mm+settled_rmse_mm+seed_rmse_mm",
                                        relative=True)
    # 0 stuck of 24 per gain set leaves a stuck rate of several % possible, at 2000 each
    # against an objective of about 300.
    assert interval.low < 0.8 * interval.estimate and interval.high > 1.3 * interval.estimate


def test_rungs_set_each_generations_episode_length(tmp_path, capsys):
    from mjxbot.tuning import settings

    given = settings.from_given({"rungs": "10x3,30x2"}, "cpu")
    assert given.generations == 5 and given.seconds == 30.0
    assert [given.episode_seconds(g) for g in range(7)] == [10, 10, 10, 30, 30, 30, 30]
    assert settings.from_given({}, "cpu").episode_seconds(3) == 30.0  # no rungs: --seconds
    for bad in ("10x", "ax3", "10x0", "0.05x2"):
        with pytest.raises(SettingError) as refused:
            settings.from_given({"rungs": bad}, "cpu")
        assert refused.value.field == "rungs"
    assert cli.main(["tune", *TINY, "--rungs", "6x2,12x1", "--out",
                     str(tmp_path / "r.json")]) == 0
    record = json.loads((tmp_path / "r.json").read_text())
    assert [g["seconds"] for g in record["tuning"]["history"]] == [6.0, 6.0, 12.0]
    assert record["tuning"]["rungs"] == "6x2,12x1"
    assert "rungs 6x2,12x1" in capsys.readouterr().out


def test_a_fresh_check_is_set_against_the_verification_it_reruns(tmp_path, capsys):
    script = load_script("check_verification")
    results = os.path.join(os.path.dirname(__file__), "..", "results")
    shipped = os.path.join(results, "seed-controller.json")
    check = json.loads(Path(results, "mobilesim-seed-controller.json").read_text())
    rerun = gains.load(shipped).record["verification"]["maps"]["map1"]["mobilesim"][
        "ratios"]["settled_rmse_mm"]["moving_mean"]["rerun"]
    never_stuck = check["ratios"]["map1"]["mobilesim"]["ratios"]["settled_rmse_mm"][
        "moving_mean"]
    for value in (rerun["low"], rerun["high"] * 1.5):  # on the edge: inside; beyond: not
        never_stuck["ratio"] = value
        path = tmp_path / "check.json"
        path.write_text(json.dumps(check))
        assert script.main([shipped, str(path)]) == 0
        out = capsys.readouterr().out
        row = next(line for line in out.splitlines()
                   if line.startswith("| map1 | settled rmse"))
        assert (f"**{value:.2f}**" in row) == (value > rerun["high"])
        assert len([line for line in out.splitlines() if line.startswith("| map")]) == 1 + 12
    assert script.main([os.path.join(results, "robust-controller.json"), str(path)]) == 2


def test_the_verdict_says_whether_the_final_comparison_settles_it():
    """Narrow enough, or wholly on one side of 1: conclusive; else it says why not."""
    from mjxbot.tuning.tune import judged

    assert judged(stats.Interval(0.50, 0.45, 0.56), 0.25) == (
        True, "conclusive: the interval is within +-25 %")
    better, worse = judged(stats.Interval(0.5, 0.3, 0.9), 0.25), judged(
        stats.Interval(1.5, 1.1, 2.5), 0.25)
    assert better[0] and "better" in better[1] and worse[0] and "worse" in worse[1]
    for unsettled in (stats.Interval(0.9, 0.5, 1.6), stats.Interval(None)):
        conclusive, why = judged(unsettled, 0.25)
        assert not conclusive and "`eval_time`" in why  # the table shows it as its flag
        from mjxbot.cli import flags
        assert "raise --eval-time" in flags.name_flags(why)


def test_with_verify_the_final_comparison_runs_mobilesims_episode_length():
    """MobileSim's ratios are set beside the comparison's, so their episodes match."""
    import argparse

    from mjxbot.cli import tune as tune_command

    parser = argparse.ArgumentParser()
    tune_command.add_parser(parser.add_subparsers())
    verified = tune_command.given(parser.parse_args(["tune", "--verify",
                                                     "--verify-seconds", "300"]))
    assert verified["eval_seconds"] == 300
    assert tune_command.given(parser.parse_args(["tune"]))["eval_seconds"] is None
    chosen = tune_command.given(parser.parse_args(["tune", "--verify", "--eval-seconds", "60"]))
    assert chosen["eval_seconds"] == 60
