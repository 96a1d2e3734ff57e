"""Output safety (issue 8, item 4): options validated before ``--out`` is touched, a user's files
never overwritten, reports written together and atomically, Ctrl-C exits 130 leaving no report."""

import json
import multiprocessing as mp_proc
import os
import signal
import subprocess
import sys
import textwrap

import pytest

from symfactor.proofs import registry
from symfactor.proofs.output import MANIFEST, OutputDir, verify
from symfactor.proofs.registry import ClaimResult
from symfactor.symbolic.errors import InvalidParameter, SymfactorError


def _main(argv):
    from symfactor.proofs.cli import main

    return main(argv)


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


# ------------------------------------------------------------------------------ OutputDir
def test_fresh_directory_gets_files_and_a_manifest_with_their_hashes(tmp_path):
    out = tmp_path / "a" / "b"
    with OutputDir(out, command="t") as od:
        od.write_text("x.json", '{"a": 1}')
        od.write_bytes("y.bin", b"\x00\x01")
        assert not (out / "x.json").exists()  # nothing visible before the commit
    assert (out / "x.json").read_text() == '{"a": 1}' and (out / "y.bin").read_bytes() == b"\x00\x01"
    files = json.loads((out / MANIFEST).read_text())["files"]
    assert set(files) == {"x.json", "y.bin"} and verify(out)
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == ["x.json", "y.bin"]
    assert not [p for p in out.iterdir() if "staging" in p.name]


def test_rerun_is_allowed_and_removes_its_own_stale_files_only(tmp_path):
    with OutputDir(tmp_path, command="check") as od:
        od.write_text("report.json", "1")
        od.write_text("report.tex", "old tex")
    with OutputDir(tmp_path, command="figures") as od:
        od.write_text("fig.txt", "fig")
    with OutputDir(tmp_path, command="check") as od:  # a rerun without --latex
        od.write_text("report.json", "2")
    assert (tmp_path / "report.json").read_text() == "2"
    assert not (tmp_path / "report.tex").exists()  # the previous run's tex would mix two reports
    assert (tmp_path / "fig.txt").read_text() == "fig" and verify(tmp_path)


def test_foreign_file_is_refused_naming_out_and_kept(tmp_path):
    (tmp_path / "thesis.tex").write_text("mine")
    with pytest.raises(InvalidParameter, match="--out") as ei:
        OutputDir(tmp_path).check()
    assert isinstance(ei.value, SymfactorError) and "thesis.tex" in str(ei.value) and "--force" in str(ei.value)
    with pytest.raises(InvalidParameter):
        with OutputDir(tmp_path) as od:
            od.write_text("thesis.tex", "overwritten")
    assert (tmp_path / "thesis.tex").read_text() == "mine"
    with OutputDir(tmp_path, force=True) as od:
        od.write_text("report.json", "ok")
    assert (tmp_path / "thesis.tex").read_text() == "mine" and (tmp_path / "report.json").read_text() == "ok"


def test_a_file_edited_since_symfactor_wrote_it_counts_as_the_users(tmp_path):
    with OutputDir(tmp_path) as od:
        od.write_text("report.md", "generated")
    (tmp_path / "report.md").write_text("generated, then annotated by hand")
    with pytest.raises(InvalidParameter, match="report.md"):
        OutputDir(tmp_path).check()


def test_subdirectory_and_file_as_out_are_refused(tmp_path):
    (tmp_path / "sub").mkdir()
    with pytest.raises(InvalidParameter, match="sub"):
        OutputDir(tmp_path).check()
    f = tmp_path / "sub" / "file"
    f.write_text("x")
    with pytest.raises(InvalidParameter, match="a directory"):
        OutputDir(f, force=True).check()


def test_exception_commits_nothing_and_leaves_the_previous_report(tmp_path):
    with OutputDir(tmp_path) as od:
        od.write_text("report.json", "first")
        od.write_text("report.md", "first")
    for exc in (RuntimeError("crash"), KeyboardInterrupt()):
        with pytest.raises(type(exc)):
            with OutputDir(tmp_path) as od:
                od.write_text("report.json", "second")
                raise exc
        assert (tmp_path / "report.json").read_text() == "first" and verify(tmp_path)
    assert not [p for p in tmp_path.iterdir() if "staging" in p.name]
    fresh = tmp_path / "new"
    with pytest.raises(RuntimeError):
        with OutputDir(fresh) as od:
            od.write_text("a.txt", "x")
            raise RuntimeError
    assert not fresh.exists()  # a directory this run created and never committed is removed


def test_path_for_must_be_written_and_names_are_plain(tmp_path):
    with pytest.raises(RuntimeError, match="never written"):
        with OutputDir(tmp_path) as od:
            od.path_for("plot.png")
    assert not (tmp_path / "plot.png").exists() and not verify(tmp_path)
    with OutputDir(tmp_path) as od:
        for bad in ("../x", "a/b", ".hidden", ""):
            with pytest.raises(ValueError):
                od.write_text(bad, "x")
        od.write_text("ok.txt", "x")


def _writer(root, tag, n):
    for i in range(n):
        with OutputDir(root, command="check") as od:
            od.write_text("report.json", json.dumps({"run": f"{tag}{i}"}))
            od.write_text("report.md", f"run {tag}{i}\n" + "x" * 20000)


def test_two_concurrent_writers_never_leave_a_mixed_report(tmp_path):
    ctx = mp_proc.get_context("fork")
    procs = [ctx.Process(target=_writer, args=(str(tmp_path), tag, 15)) for tag in "ab"]
    for p in procs:
        p.start()
    for p in procs:
        p.join(60)
        assert p.exitcode == 0
    run = json.loads((tmp_path / "report.json").read_text())["run"]
    assert (tmp_path / "report.md").read_text().splitlines()[0] == f"run {run}"
    assert verify(tmp_path)


# ------------------------------------------------------------------------------ the CLI
def test_check_refuses_a_directory_with_user_files_before_running(tmp_path, capsys, monkeypatch):
    (tmp_path / "notes.txt").write_text("keep me")
    monkeypatch.setattr(registry, "run_claims", lambda *a, **k: pytest.fail("ran before refusing --out"))
    assert _main(["check", "--only", "lemma2.toy", "--out", str(tmp_path)]) == 2
    line = _one_line(capsys.readouterr().err)
    assert "--out" in line and "notes.txt" in line and "--force" in line
    assert (tmp_path / "notes.txt").read_text() == "keep me" and not (tmp_path / "report.json").exists()


def test_check_force_writes_beside_user_files_and_reruns_are_allowed(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("keep me")
    assert _main(["check", "--only", "lemma2.toy", "--out", str(tmp_path), "--force", "--json"]) == 0
    assert (tmp_path / "notes.txt").read_text() == "keep me" and verify(tmp_path)
    clean = tmp_path / "clean"
    for _ in range(2):
        assert _main(["check", "--only", "lemma2.toy", "--out", str(clean), "--json"]) == 0
    capsys.readouterr()
    assert verify(clean) and json.loads((clean / "report.json").read_text())["claims"][0]["id"] == "lemma2.toy"


@pytest.mark.parametrize("argv", [
    ["figures", "--only", ","], ["figures", "--only", ""], ["figures", "--only", "fig9"],
    ["figures", "--only", "fig2a,,fig4"], ["figures", "--dps", "3"],
    ["check", "--only", ","], ["check", "--only", "no-such-claim"], ["check", "--dps", "2"],
    ["analyze", "--policy", "t", "--strides", "0"], ["analyze", "--policy", "t+", "--strides", "5"],
    ["analyze", "--policy", "t", "--guess", "1"],
])
def test_bad_options_are_refused_before_out_is_created(tmp_path, capsys, argv):
    out = tmp_path / "never"
    assert _main(argv + ["--out", str(out)]) == 2
    line = _one_line(capsys.readouterr().err)
    assert line.startswith("symfactor: error:")
    assert not out.exists()


def test_derive_latex_refuses_a_directory_with_user_files(tmp_path, capsys):
    (tmp_path / "paper.tex").write_text("mine")
    assert _main(["derive", "latex", "--out", str(tmp_path)]) == 2
    assert "--out" in _one_line(capsys.readouterr().err)
    assert (tmp_path / "paper.tex").read_text() == "mine" and not (tmp_path / "symfactor-derivations.tex").exists()


@pytest.fixture
def interrupting_claim():
    registry.all_claims()

    @registry.claim("zz.test.interrupt", "Test (0)", "a check interrupted by Ctrl-C", "numeric", expect="confirmed")
    def _f(ctx):
        raise KeyboardInterrupt

    yield "zz.test.interrupt"
    registry._CLAIMS.pop("zz.test.interrupt", None)


def test_keyboard_interrupt_exits_130_and_leaves_no_report(tmp_path, capsys, interrupting_claim):
    fresh = tmp_path / "fresh"
    assert _main(["check", "--only", f"lemma2.toy,{interrupting_claim}", "--out", str(fresh)]) == 130
    assert _one_line(capsys.readouterr().err) == "symfactor: interrupted"
    assert not fresh.exists()
    # an earlier complete report in the directory stays exactly as it was
    old = tmp_path / "old"
    assert _main(["check", "--only", "lemma2.toy", "--out", str(old), "--json"]) == 0
    before = {p.name: p.read_bytes() for p in old.iterdir() if p.is_file()}
    capsys.readouterr()
    assert _main(["check", "--only", f"eq15*,{interrupting_claim}", "--out", str(old)]) == 130
    assert {p.name: p.read_bytes() for p in old.iterdir() if p.is_file()} == before and verify(old)


def test_sigint_in_a_real_process_exits_130_with_one_line(tmp_path):
    out = tmp_path / "report"
    script = textwrap.dedent(f"""
        import sys, time
        from symfactor.proofs import registry
        def slow(c, ctx):
            sys.stderr.write("ready\\n"); sys.stderr.flush()
            time.sleep(60)
        registry.run_claim = slow
        from symfactor.proofs.cli import main
        sys.exit(main(["check", "--only", "lemma2.toy", "--out", {str(out)!r}, "--json"]))
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stderr.readline().strip() == "ready"
        proc.send_signal(signal.SIGINT)
        out_text, err_text = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130
    assert _one_line(err_text) == "symfactor: interrupted" and out_text == ""
    assert not out.exists()


def test_figures_and_analyze_write_through_output_dir(tmp_path, monkeypatch):
    """The write paths of figures and analyze stage into OutputDir (no file appears before commit)."""
    from symfactor.proofs import analyze as an
    from symfactor.proofs import figures as fg

    seen = []
    monkeypatch.setitem(fg.FIGURES, "fig4", lambda: {"caption": "c", "v": 1})

    class _Fig:
        def savefig(self, path, dpi=None):
            seen.append(os.path.exists(tmp_path / "f" / "fig4.png"))
            open(path, "wb").write(b"png")

    monkeypatch.setitem(fg._PLOTTERS, "fig4", lambda data: _Fig())
    monkeypatch.setattr(fg, "_plt", lambda: type("P", (), {"close": staticmethod(lambda f: None)}))
    recs = fg.write_figures(tmp_path / "f", ["fig4"], progress=False)
    assert seen == [False, False] and verify(tmp_path / "f")
    assert sorted(os.path.basename(f) for f in recs[0]["files"]) == ["fig4.json", "fig4.pdf", "fig4.png", "fig4.txt"]
    monkeypatch.setattr(an, "analyze", lambda *a, **k: {"errors": [], "fixed_points": []})
    monkeypatch.setattr(an, "markdown", lambda r: "# md\n")
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "mine.md").write_text("x")
    with pytest.raises(InvalidParameter, match="--out"):
        an.write_analysis(tmp_path / "a", None, None, portrait=False)
    an.write_analysis(tmp_path / "b", None, None, portrait=False)
    assert verify(tmp_path / "b") and (tmp_path / "b" / "analysis.md").read_text() == "# md\n"


def test_prune_false_keeps_the_other_files_of_the_same_command(tmp_path):
    with OutputDir(tmp_path, command="figures", prune=False) as od:
        od.write_text("fig2a.txt", "a")
        od.write_text("fig4.txt", "old 4")
    with OutputDir(tmp_path, command="figures", prune=False) as od:  # figures --only fig4
        od.write_text("fig4.txt", "new 4")
    assert (tmp_path / "fig2a.txt").read_text() == "a" and (tmp_path / "fig4.txt").read_text() == "new 4"
    assert set(json.loads((tmp_path / MANIFEST).read_text())["files"]) == {"fig2a.txt", "fig4.txt"}
    assert verify(tmp_path)


# ------------------------------------------------------------------------------ sweep / atlas plot
_SWEEP = ["sweep", "--grid", "E0=1.9:2.1:2", "--policy", "pi/2-k*t", "--param", "k=1", "--workers", "1"]


def test_sweep_refuses_user_files_in_out_before_computing(tmp_path, capsys):
    own = tmp_path / "own"
    own.mkdir()
    (own / "stability.png").write_text("MINE")
    (own / "bifurcations.json").write_text("MINE")
    assert _main(_SWEEP + ["--out", str(own)]) == 2
    line = _one_line(capsys.readouterr().err)
    assert "--out" in line and "stability.png" in line and "bifurcations.json" in line and "--force" in line
    assert sorted(os.listdir(own)) == ["bifurcations.json", "stability.png"]
    assert (own / "stability.png").read_text() == "MINE" and (own / "bifurcations.json").read_text() == "MINE"


@pytest.mark.parametrize("addr", ["http://x", "tcp://", "tcp://h:notaport", "x", "tcp://h:0", "tcp://h:70000"])
def test_sweep_malformed_scheduler_is_one_line_and_creates_no_out(tmp_path, capsys, addr):
    out = tmp_path / "new"
    assert _main(_SWEEP[:-2] + ["--scheduler", addr, "--out", str(out)]) == 2
    line = _one_line(capsys.readouterr().err)
    assert "--scheduler" in line and addr in line and "tcp://HOST:PORT" in line
    assert not out.exists()


def test_sweep_unreachable_scheduler_creates_no_out(tmp_path, capsys, monkeypatch):
    import dask.distributed

    def refuse(addr, timeout=None):  # what Client raises for a host with no scheduler, without the 10 s wait
        raise OSError(f"Timed out trying to connect to {addr}")

    monkeypatch.setattr(dask.distributed, "Client", refuse)
    out = tmp_path / "new"
    assert _main(_SWEEP[:-2] + ["--scheduler", "tcp://127.0.0.1:9", "--out", str(out)]) == 2
    line = _one_line(capsys.readouterr().err)
    assert "--scheduler" in line and "tcp://127.0.0.1:9" in line
    assert not out.exists()


def test_atlas_plot_of_a_corrupt_or_foreign_atlas_is_one_line(tmp_path, capsys):
    fake = tmp_path / "fake"
    (fake / "atlas.zarr").mkdir(parents=True)
    (fake / "atlas.zarr" / ".zgroup").write_text("x\n")
    assert _main(["atlas", "plot", str(fake)]) == 2
    line = _one_line(capsys.readouterr().err)
    assert "atlas" in line and str(fake) in line
    assert sorted(os.listdir(fake)) == ["atlas.zarr"] and (fake / "atlas.zarr" / ".zgroup").read_text() == "x\n"


def test_sweep_rerun_resumes_and_atlas_plot_refuses_a_foreign_figure(tmp_path, capsys):
    out = tmp_path / "ok"
    argv = _SWEEP + ["--no-refine", "--out", str(out)]
    assert _main(argv) == 0
    files = json.loads((out / MANIFEST).read_text())["files"]
    assert {"bifurcations.json", "stability.png", "stability.pdf"} <= set(files)
    capsys.readouterr()
    assert _main(argv) == 0 and "1 already done" in capsys.readouterr().out  # a rerun resumes
    assert _main(["atlas", "plot", str(out)]) == 0  # figures symfactor wrote are replaced
    capsys.readouterr()
    (out / "stability.pdf").write_text("MINE")
    assert _main(["atlas", "plot", str(out)]) == 2
    line = _one_line(capsys.readouterr().err)
    assert "stability.pdf" in line and "--force" in line and (out / "stability.pdf").read_text() == "MINE"
    assert _main(argv) == 2  # the sweep's own plot would replace it too
    assert "stability.pdf" in _one_line(capsys.readouterr().err)
    assert (out / "stability.pdf").read_text() == "MINE"
    assert _main(["atlas", "plot", str(out), "--force"]) == 0
    assert (out / "stability.pdf").read_bytes().startswith(b"%PDF")
    (out / "notes.txt").write_text("MINE")
    assert _main(argv) == 2
    assert "notes.txt" in _one_line(capsys.readouterr().err) and (out / "notes.txt").read_text() == "MINE"
