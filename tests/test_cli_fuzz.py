"""Random command lines never produce a traceback: exit 0, 1 (numerical) or 2 (bad input), one line."""

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hasctl.cli import main

ROADS = ["iso8608:C", "iso8608:Z", "iso8608", "bump:0.05", "bump:0.08:2", "bump:x", "bump:0.1:-1", "step:0.05",
         "step:nan", "pothole:0.05", "pothole:-1", "sweep:0.01", "sweep:0.01:30:1", "flat", "flat:1", "", ":"]
VALUES = ["0.05", "0.2", "-1", "0", "nan", "inf", "x", "1e9", "3"]
OPTS = {
    "simulate": ["--design", "--road", "--speed-kmh", "--duration", "--seed", "--dt", "--noise", "--delay",
                 "--engine", "--params", "--json"],
    "linearize": ["--plant", "--valve-command", "--sprung-mass", "--reduce", "--params", "--json"],
    "reproduce-seed": ["--duration", "--json"],
    "designs": ["--json"],
    "params": ["--params", "--list", "--json"],
}
CHOICES = {"--design": ["passive", "valve-closed", "lqr", "warp"], "--road": ROADS, "--plant": ["hydraulic", "x"],
           "--engine": ["fused", "python", "warp"], "--params": ["thesis", "upgraded", "racing"],
           "--noise": ["p_a=1e4", "p_a", "body_acc=-1", "x=1"], "--duration": ["0.05", "0.2", "-1", "x", "nan"],
           "--reduce": ["8", "0", "99", "x"]}


@st.composite
def command_lines(draw):
    cmd = draw(st.sampled_from(sorted(OPTS) + ["bogus", "--version-nope", "--version"]))
    argv = [cmd]
    for opt in draw(st.lists(st.sampled_from(OPTS.get(cmd, ["--x"])), max_size=4)):
        argv.append(opt)
        if opt not in ("--json", "--list"):
            argv.append(draw(st.sampled_from(CHOICES.get(opt, VALUES))))
    if cmd == "simulate" and "--duration" not in argv:
        argv += ["--duration", "0.05"]          # keep the runs short
    if cmd == "reproduce-seed" and "--duration" not in argv:
        argv += ["--duration", "0.2"]
    return argv


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(argv=command_lines())
def test_random_command_lines_never_trace_back(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as exc:                # --help only
        code = exc.code
    out, err = capsys.readouterr()
    assert code in (0, 1, 2), (argv, code)
    assert "Traceback" not in err and "Traceback" not in out, argv
    if code in (1, 2):
        assert len(err.strip().splitlines()) == 1, (argv, err)
