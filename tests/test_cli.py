"""The ``pyhidem`` console script: bad input ends with one line (no
traceback), Ctrl-C with the resume hint, --quiet is quiet, warnings for too
many ranks and an unstable dt, --set of the preset/size refused, `presets`
lists every parameter, a failing 2-rank run keeps its ERROR text."""

from __future__ import annotations

import dataclasses
import signal
import subprocess
import time
from pathlib import Path

import pytest
from conftest import cli_command as _cli
from conftest import source_env as _env
from test_runner import RESUME, RUN_JSON, deck, make_dir

from pyhidem import cli
from pyhidem.deck import write_scene
from pyhidem.folder import RunFolder
from pyhidem.scene import Scene, preset


def main(capsys, *argv):
    rc = cli.main(list(argv))
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def one_line_error(err: str, *words):
    lines = [ln for ln in err.splitlines() if ln.strip() and "warning:" not in ln]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


# --------------------------------------------------------------------------
# bad input: one line, no traceback


@pytest.mark.parametrize(
    "argv, words",
    [
        (["run", "{d}", "--np", "0"], ["pyhidem run:", "--np must be an integer >= 1, got 0"]),
        (["run", "{d}", "--np", "-3"], ["--np must be an integer >= 1"]),
        (["run", "{d}", "--np", "2", "--launcher", "bogus"], ["pyhidem run:", "unknown launcher 'bogus'"]),
        (["run", "{d}/nowhere"], ["pyhidem run:", "is not a folder"]),
        (["probe", "{d}", "--jobs", "0"], ["pyhidem probe:", "--jobs must be an integer >= 1, got 0"]),
        (["probe", "{d}", "--np", "0"], ["pyhidem probe:", "--np must be an integer >= 1"]),
    ],
)
def test_bad_run_and_probe_arguments_are_one_line(tmp_path, capsys, argv, words):
    d = make_dir(tmp_path)
    rc, out, err = main(capsys, *[a.format(d=d) for a in argv])
    assert rc == 2
    one_line_error(err, *words)
    assert not (d / "log.lammps").exists() and not (d / RunFolder.LOCK).exists()


def test_deck_out_that_is_a_file_or_unwritable(tmp_path, capsys):
    f = tmp_path / "afile"
    f.write_text("mine")
    rc, _, err = main(capsys, "deck", "sea-ice", "--out", str(f))
    assert rc == 2
    one_line_error(err, "pyhidem deck:", "is a file")
    assert f.read_text() == "mine"
    for bad in (f / "sub", Path("/proc/pyhidem-no-such-folder")):
        rc, _, err = main(capsys, "deck", "sea-ice", "--out", str(bad))
        assert rc == 2
        one_line_error(err, "pyhidem deck:", "cannot create the folder")


@pytest.mark.parametrize("item", ["preset=ice-shelf", "size=demo", " size = paper"])
def test_set_preset_or_size_is_refused(tmp_path, capsys, item):
    out = tmp_path / "x"
    rc, _, err = main(capsys, "deck", "sea-ice", "--out", str(out), "--set", item)
    assert rc == 2
    one_line_error(err, "cannot be set with --set")
    assert not out.exists()


def test_deck_with_results_refuses_then_replaces(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(capsys, "deck", "sea-ice", "--out", str(out))[0] == 0
    (out / "restart" / "restart.10.restart").write_text("x")
    (out / "breaks.txt").write_text("x")
    rc, _, err = main(capsys, "deck", "sea-ice", "--out", str(out), "--set", "strain_rate=0.01")
    assert rc == 2
    one_line_error(err, "holds the results of an earlier run", "--replace")
    assert (out / "breaks.txt").exists()
    rc, stdout, err = main(capsys, "deck", "sea-ice", "--out", str(out), "--set", "strain_rate=0.01", "--replace")
    assert rc == 0 and "--replace: deleted" in stdout
    assert not (out / "breaks.txt").exists() and not (out / "restart" / "restart.10.restart").exists()


def test_deck_warns_when_dt_exceeds_the_stability_bound(tmp_path, capsys):
    from pyhidem.timestep import choose_timestep

    bounds = choose_timestep(preset("sea-ice", "tiny"))[1]
    bound = min(bounds.values())
    rc, _, err = main(capsys, "deck", "sea-ice", "--out", str(tmp_path / "a"), "--set", f"dt={1.7 * bound!r}")
    assert rc == 0
    warn = [ln for ln in err.splitlines() if "stability bound" in ln]
    assert len(warn) == 1 and "1.70 x the stability bound" in warn[0] and "unstable" in warn[0]
    # below the bound, and with the default dt: no such warning
    for extra in ([f"dt={0.9 * bound!r}"], []):
        args = ["deck", "sea-ice", "--out", str(tmp_path / f"b{len(extra)}")]
        for e in extra:
            args += ["--set", e]
        rc, _, err = main(capsys, *args)
        assert rc == 0 and "stability bound" not in err
    # each warning once, as one line
    assert all(ln.startswith("pyhidem deck: warning:") for ln in err.splitlines())
    assert len(err.splitlines()) == len(set(err.splitlines()))


def test_presets_lists_every_parameter(capsys):
    rc, out, err = main(capsys, "presets")
    assert rc == 0 and err == ""
    names = {f.name for f in dataclasses.fields(Scene)} - {"preset", "size"}
    listed = {ln.split()[0] for ln in out.split("parameters", 1)[1].splitlines()[2:] if ln.strip()}
    assert listed == names
    for want in ("sea-ice   tiny", "ice-shelf paper", "--set name=value"):
        assert want in out
    row = next(ln for ln in out.splitlines() if ln.split()[:1] == ["strain_rate"])
    assert "sea-ice/demo 0.0002" in row and "0.01" in row.split()[2]


# --------------------------------------------------------------------------
# run: quiet, warnings, Ctrl-C


def test_run_quiet_prints_nothing(tmp_path, capsys):
    d = make_dir(tmp_path)
    rc, out, err = main(capsys, "run", str(d), "--quiet")
    assert rc == 0 and out == "" and err == ""
    rc, out, err = main(capsys, "run", str(d))
    assert rc == 0 and out.startswith("done: 100 steps") and "pyhidem run: step" in err


@pytest.mark.mpi
def test_run_warns_when_np_exceeds_the_cores(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(cli, "_cores", lambda: 1)
    d = make_dir(tmp_path)
    rc, out, err = main(capsys, "run", str(d), "--np", "2", "--quiet")
    assert rc == 0
    assert err.strip() == (
        "pyhidem run: warning: --np 2 is more than the 1 cores here: the ranks share cores and run slower than on fewer"
    )
    # a cluster launcher's ranks are on other machines: no warning
    cli._check_ranks("run", 64, "--np 64", "srun --mpi=pmi2")
    assert capsys.readouterr().err == ""


def test_ctrl_c_ends_with_one_line_and_the_resume_hint(tmp_path):
    d = make_dir(
        tmp_path,
        deck(n=8, run="run 400000", restart="restart 100 restart/restart.*.restart"),
        resume_deck=RESUME,
        run_json=dict(RUN_JSON, total_steps=400000),
    )
    # Python's own SIGINT handler in the child even when this job ignores SIGINT
    proc = subprocess.Popen(
        _cli("run", str(d)),
        env=_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        end = time.monotonic() + 60
        while not list((d / "restart").glob("*.restart")):
            assert time.monotonic() < end and proc.poll() is None, "no restart file came"
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130
    assert "Traceback" not in err and "KeyboardInterrupt" not in err
    last = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("pyhidem run: step")]
    assert len(last) == 1, err
    assert last[0].startswith("pyhidem run: interrupted") and f"resume with: pyhidem run {d}" in last[0]
    assert "restart/restart." in last[0]
    assert not (d / RunFolder.LOCK).exists()


# --------------------------------------------------------------------------
# a failing 2-rank run keeps its ERROR text


@pytest.mark.mpi
def test_failing_two_rank_run_always_quotes_its_error(tmp_path, capsys):
    """A tiny deck that fails on both ranks at step 4 (dt 20x too large with
    fracture off: the beams stretch past their neighbours). The launcher tears
    the ranks down when the first aborts and sometimes drops the other's and
    even its own screen output; the message must still quote an ERROR line."""
    s = preset("sea-ice", "tiny", dt=0.01)
    d = tmp_path / "run"
    write_scene(s, d)
    text = (d / "in.lammps").read_text()
    lines = [ln + " break no" if ln.startswith("bond_coeff      1 ") else ln for ln in text.splitlines()]
    (d / "in.lammps").write_text("\n".join(lines) + "\n")
    for _ in range(12):  # (without the log's ERROR line 1 run in 6 to 10 lost it here)
        rc, out, err = main(capsys, "run", str(d), "--np", "2", "--fresh", "--quiet")
        assert rc == 1
        assert err.startswith("pyhidem run: ERROR"), err[-2000:]
        assert "Traceback" not in err


def test_ctrl_c_of_probe_stops_every_probe_at_once(tmp_path):
    """probe --jobs 2 on Ctrl-C: the running probes' LAMMPS groups end, no
    queued probe starts, one line, status 130, the lock is gone."""
    d = tmp_path / "run"
    (d / "checkpoints").mkdir(parents=True)
    for tag in ("d0.99", "d0.9", "d0.8", "d0.7", "d0.6", "d0.5"):
        (d / "checkpoints" / f"ckpt.{tag}.restart").write_text("x")
    import json

    (d / "run.json").write_text(
        json.dumps(
            {
                "deck": "in.lammps",
                "thermo_columns": {"step": "Step"},
                "checkpoint_glob": "checkpoints/ckpt.*.restart",
                "probes": {"G": {"deck": "probe_G.lammps"}},
            }
        )
    )
    (d / "probe_G.lammps").write_text(deck(n=8, run="run 2000000", restart=""))
    proc = subprocess.Popen(
        _cli("probe", str(d), "--jobs", "2"),
        env=_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        end = time.monotonic() + 60
        while len((RunFolder(d).lock_info() or {}).get("groups", [])) < 2:
            assert time.monotonic() < end and proc.poll() is None, proc.stderr.read()
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        t0 = time.monotonic()
        out, err = proc.communicate(timeout=60)
        assert time.monotonic() - t0 < 15
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130
    one_line_error(err, "pyhidem probe: interrupted")
    assert not (d / RunFolder.LOCK).exists()
    from test_runner import wait_gone

    assert wait_gone(d) == []


def test_python_m_pyhidem_is_the_command():
    """`python -m pyhidem presets` prints what `pyhidem presets` prints, exit 0;
    a bad subcommand exits 2 (argparse) both ways."""
    import subprocess
    import sys
    from pathlib import Path

    bin_ = Path(sys.executable).parent
    a = subprocess.run([sys.executable, "-m", "pyhidem", "presets"], capture_output=True, text=True)
    b = subprocess.run([str(bin_ / "pyhidem"), "presets"], capture_output=True, text=True)
    assert a.returncode == b.returncode == 0 and a.stdout == b.stdout and "sea-ice" in a.stdout
    bad = subprocess.run([sys.executable, "-m", "pyhidem", "no-such-command"], capture_output=True, text=True)
    assert bad.returncode == 2
