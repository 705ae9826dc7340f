"""pipeline/options.py: every RunOptions field's flag, and the command lines cli.py builds from them."""

import dataclasses
import subprocess
import sys
from pathlib import Path

import pytest

import cli
from pipeline.options import (
    OptionFlag,
    RunOptions,
    option_flags,
    parse_fraction,
    parse_int,
    parse_metres,
    parse_positive_int,
    parse_positive_metres,
)

ROOT = Path(__file__).resolve().parents[2]


def _help(*args) -> str:
    """The help of ``arlayout ARGS --help``, its lines joined (argparse wraps them)."""
    r = subprocess.run([sys.executable, str(ROOT / "cli.py"), *args, "--help"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return " ".join(r.stdout.split())


def test_every_field_has_a_flag_with_help():
    flags = option_flags()
    assert list(flags) == [f.name for f in dataclasses.fields(RunOptions)]
    assert all(isinstance(f, OptionFlag) and f.flag.startswith("--") and len(f.help) > 20 for f in flags.values())
    assert len({f.flag for f in flags.values()}) == len(flags)
    for name, f in flags.items():  # a default the help states is the field's own
        if "(default " in f.help:
            assert "{default}" in f.help, name


def test_choices_come_from_the_registries(monkeypatch):
    import models.segment
    from models.ade20k import GROUND_MODES

    assert option_flags()["segmenter"].choices() == models.segment.available_segmenters()
    assert option_flags()["ground"].choices() == GROUND_MODES
    monkeypatch.setitem(models.segment._REGISTRY, "mine", "models.grabcut:GrabCutSegmenter")
    args = cli._build_main_parser().parse_args(["room.jpg", "-f", "l.yaml", "--segmenter", "mine"])
    assert cli._options(args) == RunOptions(segmenter="mine")


def test_a_command_line_gives_the_options_it_names():
    line = ["room.jpg", "-f", "l.yaml", "--board", "7x5", "--square", "25mm", "--camera", "c.yaml", "--seed", "4",
            "--segmenter", "grabcut", "--segmenter-model", "card.yaml", "--max-pixels", "2000000",
            "--min-floor-fraction", "0.05", "--simplify", "0.01", "--max-distance", "8", "--camera-clearance", "0.5",
            "--variants", "3", "--format", "jpg", "--scenario", "after supper", "--strict", "--ground", "outdoor"]
    want = RunOptions(board="7x5", square="25mm", camera_file="c.yaml", seed=4, segmenter="grabcut",
                      segmenter_model="card.yaml", max_pixels=2_000_000, min_floor_fraction=0.05, simplify_m=0.01,
                      max_distance_m=8.0, camera_clearance_m=0.5, variants=3, format="jpg", scenario="after supper",
                      strict=True, ground="outdoor")
    assert cli._options(cli._build_main_parser().parse_args(line)) == want
    assert {f.name for f in dataclasses.fields(RunOptions) if getattr(want, f.name) == getattr(RunOptions(), f.name)} == set()
    assert cli._options(cli._build_main_parser().parse_args(line[:3])) == RunOptions()


def test_every_help_lists_every_option_with_its_help():
    defaults = RunOptions()
    for sub in ((), ("batch",), ("edit",)):
        text = _help(*sub)
        for name, f in option_flags().items():
            words = " ".join(f.help.format(default=getattr(defaults, name), choices="").split())
            assert f"[{f.flag}" in text and (words[:40] in text or (sub, name) == (("edit",), "seed")), (sub, name)
    main = _help()
    assert "default 9x6" in main and "(default 100000000)" in main and "{default}" not in main


def test_segment_takes_a_few_with_its_own_help():
    text = _help("segment")
    assert "use its priors (default: no board, no priors)" in text and "--ground {indoor,outdoor,auto}" in text
    assert "--variants" not in text and "--strict" not in text
    import argparse

    p = argparse.ArgumentParser()
    cli._add_run_options(p, ("segmenter", "board"), help=cli.SEGMENT_HELP)
    assert cli._options(p.parse_args(["--segmenter", "onnx"])) == RunOptions(segmenter="onnx")


@pytest.mark.parametrize("flag, bad, says", [
    ("--variants", "0", "must be a whole number of at least 1, got '0'"),
    ("--seed", "two", "must be a whole number, got 'two'"),
    ("--max-distance", "0", "must be a distance in metres, more than 0, got '0'"),
    ("--min-floor-fraction", "5%", "must be a fraction from 0 up to 1"),
    ("--format", "gif", "invalid choice: 'gif'"),
])
def test_bad_words_are_usage_errors(capsys, flag, bad, says):
    with pytest.raises(SystemExit) as e:
        cli._build_main_parser().parse_args(["room.jpg", "-f", "l.yaml", flag, bad])
    assert e.value.code == 2 and says in capsys.readouterr().err


def test_parse_functions():
    assert parse_int("12") == 12 and parse_positive_int(3) == 3 and parse_metres(0) == 0.0
    assert parse_positive_metres("2.5") == 2.5 and parse_fraction(0.5) == 0.5
    for f, bad in ((parse_int, True), (parse_int, "1e3"), (parse_positive_int, "-2"), (parse_metres, "inf"),
                   (parse_positive_metres, "-1"), (parse_fraction, "nan")):
        with pytest.raises(ValueError, match=r"must be a "):
            f(bad)


def test_edit_refuses_run_options_for_a_finished_run(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(["edit", str(tmp_path), "--variants", "2", "--strict"])
    assert e.value.code == 2
    assert f"--variants, --strict only apply with a PHOTO to furnish; {tmp_path} is a finished run" in capsys.readouterr().err
