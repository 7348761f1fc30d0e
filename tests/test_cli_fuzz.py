"""Random command lines never produce a traceback: exit 0, 1 (numerical) or 2 (bad input), one line."""

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hasctl.cli import main

ROADS = ["iso8608:C", "iso8608:Z", "iso8608", "bump:0.05", "bump:0.08:2", "bump:x", "bump:0.1:-1", "step:0.05",
         "step:nan", "pothole:0.05", "pothole:-1", "sweep:0.01", "sweep:0.01:30:1", "flat", "flat:1", "", ":"]
VALUES = ["0.05", "0.2", "-1", "0", "nan", "inf", "x", "1e9", "3"]
OPTS = {
    "simulate": ["--design", "--road", "--speed-kmh", "--duration", "--seed", "--dt", "--noise", "--delay",
                 "--engine", "--params", "--fault", "--out", "--json"],
    "linearize": ["--plant", "--valve-command", "--sprung-mass", "--reduce", "--params", "--units", "--states",
                  "--json"],
    "sweep": ["--designs", "--vary", "--samples", "--road-class", "--speed-kmh", "--road-seeds", "--duration",
              "--workers", "--resume", "--out", "--json"],
    "export": ["--design", "--params", "--out"],
    "reproduce-seed": ["--duration", "--json"],
    "designs": ["--json"],
    "params": ["--params", "--list", "--json"],
}
CHOICES = {"--design": ["passive", "valve-closed", "lqr", "warp"], "--road": ROADS, "--plant": ["hydraulic", "x"],
           "--engine": ["fused", "python", "warp"], "--params": ["thesis", "upgraded", "racing"],
           "--noise": ["p_a=1e4", "p_a", "body_acc=-1", "x=1"], "--duration": ["0.05", "0.2", "-1", "x", "nan"],
           "--reduce": ["8", "0", "99", "x"],
           "--fault": ["pump-loss@0.01", "seal-leak@0.01:0.5", "slow-spool@0.02", "gas-loss@0:2", "noisy-sensor@0.01",
                       "noisy-sensor@0.01:susp_vel", "sensor-dropout@0.01:x", "bogus@1", "pump-loss@x", "valve-stuck@9"],
           "--units": ["si", "engineering", "mks"], "--states": ["si", "engineering", "x"],
           "--designs": ["lqr", "passive,lqr", "warp", "lqr,lqr"],
           "--vary": ["sprung_mass=0.9:1.1", "name=1,2", "sprung_mass=-1:1", "piston_clearance=1:1e6", "x", "damping=0.5,2"],
           "--samples": ["1", "2", "0", "1e8", "x"], "--road-class": ["C", "C,D", "Z", ""],
           "--road-seeds": ["1", "-1", "1,2", "x"], "--workers": ["1", "0", "x"],
           "--out": ["@tmp", "@file", "/proc/nope"]}


@st.composite
def command_lines(draw):
    cmd = draw(st.sampled_from(sorted(OPTS) + ["bogus", "--version-nope", "--version"]))
    argv = [cmd]
    for opt in draw(st.lists(st.sampled_from(OPTS.get(cmd, ["--x"])), max_size=4)):
        argv.append(opt)
        if opt not in ("--json", "--list"):
            argv.append(draw(st.sampled_from(CHOICES.get(opt, VALUES))))
    if cmd in ("simulate", "sweep") and "--duration" not in argv:
        argv += ["--duration", "0.05"]          # keep the runs short
    if cmd == "sweep":
        argv += ["--workers", "1"] if "--workers" not in argv else []
        if "--samples" not in argv:
            argv += ["--samples", "1"]
        if "--vary" not in argv:
            argv += ["--vary", "sprung_mass=0.9:1.1"]
    if cmd == "reproduce-seed" and "--duration" not in argv:
        argv += ["--duration", "0.2"]
    return argv


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(argv=command_lines())
def test_random_command_lines_never_trace_back(argv, capsys, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("fuzz")
    (tmp / "file").write_text("")
    argv = [str(tmp / "out") if a == "@tmp" else str(tmp / "file" / "out") if a == "@file" else a for a in argv]
    if argv[0] in ("sweep", "export") and "--out" not in argv:
        argv += ["--out", str(tmp / "out")]
    try:
        code = main(argv)
    except SystemExit as exc:                # --help only
        code = exc.code
    out, err = capsys.readouterr()
    assert code in (0, 1, 2), (argv, code)
    assert "Traceback" not in err and "Traceback" not in out, argv
    if code in (1, 2):
        assert len(err.strip().splitlines()) == 1, (argv, err)
