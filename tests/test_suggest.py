""""Did you mean" for mistyped scenario, controller, axis and option values (one line, exit 2)."""

import pytest

from design.suggest import Parser, did_you_mean, unknown_name


def test_did_you_mean_picks_the_closest_known_name():
    assert did_you_mean("mrac_fs", ["mrac_of", "mrac_fsf", "lqr"]) == " (did you mean 'mrac_fsf'?)"
    assert did_you_mean("zzz", ["pitch", "roll"]) == ""
    assert unknown_name("axis", "pich", ["pitch", "roll", "yaw"]) == (
        "unknown axis 'pich' (did you mean 'pitch'?); known: pitch, roll, yaw")


def test_parser_error_is_one_line_with_hint(capsys):
    p = Parser(prog="tool")
    p.add_argument("--plant", choices=["nonlinear", "linear", "rig"])
    with pytest.raises(SystemExit) as e:
        p.parse_args(["--plant", "rigg"])
    err = capsys.readouterr().err
    assert e.value.code == 2
    assert err == ("tool: error: argument --plant: invalid choice 'rigg' (did you mean 'rig'?; "
                   "choose from 'nonlinear', 'linear', 'rig')\n")


def test_parser_other_errors_are_one_line(capsys):
    p = Parser(prog="tool")
    p.add_argument("--n", type=int)
    with pytest.raises(SystemExit) as e:
        p.parse_args(["--n", "x"])
    err = capsys.readouterr().err
    assert e.value.code == 2 and err.count("\n") == 1 and err.startswith("tool: error: argument --n")


@pytest.mark.parametrize("argv, hint", [
    (["run", "mrac_fs"], "did you mean 'mrac_fsf'?"),
    (["run", "mrac_fsf", "--plant", "rigg"], "did you mean 'rig'?"),
    (["montecarlo", "mrac_fss", "--n", "2"], "did you mean 'mrac_fsf'?"),
])
def test_hover_sim_typo_lines(argv, hint, capsys):
    from sim.commands.hover_sim import main

    try:
        code = main(argv)
    except SystemExit as e:
        code = e.code
    err = capsys.readouterr().err
    assert code == 2 and hint in err and err.count("\n") == 1 and "Traceback" not in err


@pytest.mark.parametrize("argv, hint", [
    (["gains", "--variant", "mrac_fs"], "did you mean 'mrac_fsf'?"),
    (["gains", "--axis", "pich"], "did you mean 'pitch'?"),
    (["gains", "--format", "tabel"], "did you mean 'table'?"),
])
def test_hover_design_typo_lines(argv, hint, capsys):
    from sim.commands.hover_design import main

    try:
        code = main(argv)
    except SystemExit as e:
        code = e.code
    err = capsys.readouterr().err
    assert code == 2 and hint in err and err.count("\n") == 1
