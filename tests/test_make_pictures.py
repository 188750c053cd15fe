"""docs/make_pictures.py: every picture a page shows has a command on a page that makes it, and
every picture the script makes is shown (nothing is run here: the script takes ~30 s)."""

import importlib.util
import shutil
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def mp():
    spec = importlib.util.spec_from_file_location("make_pictures", ROOT / "docs" / "make_pictures.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["make_pictures"] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    yield module
    del sys.modules["make_pictures"]


def test_the_script_makes_exactly_the_pictures_the_pages_show(mp):
    made, shown = set(mp.pictures()), mp.referenced()
    assert shown, "no page shows a picture?"
    assert made == shown, (f"shown but never made: {sorted(shown - made)}; "
                           f"made but never shown: {sorted(made - shown)}")
    on_disk = {p.name for p in (ROOT / "labs" / "img").iterdir()}
    assert on_disk == shown, f"in labs/img but not shown: {sorted(on_disk - shown)}"


def test_every_job_runs_wblab_and_writes_its_picture(mp):
    for name, job in mp.pictures().items():
        assert job.commands and all(c.startswith("wblab ") for c in job.commands), name
        if job.copy_from is None:
            assert any(f"labs/img/{name}" in c for c in job.commands), name
        else:  # written elsewhere, copied: the page must show that very command
            assert job.commands[0] in (ROOT / job.page).read_text(encoding="utf-8")


def test_committed_pictures_are_small():
    for p in (ROOT / "labs" / "img").iterdir():
        assert p.suffix in (".png", ".gif"), p.name  # no MP4s in the repository
        assert p.stat().st_size < 1_000_000, p.name


def test_a_block_is_run_whole_and_inline_commands_count(mp):
    page = ("text\n\n```console\nwblab simulate --out out/r.csv\n"
            "wblab animate -t out/r.csv --at 1 --out labs/img/a.png   # a comment\n```\n\n"
            "```text\nwrote frame\n```\n\nthen `wblab animate --phi 5 --out labs/img/b.png` too\n")
    jobs = {j.name: j for j in mp.page_jobs("labs/x.md", page)}
    assert set(jobs) == {"a.png", "b.png"}
    assert jobs["a.png"].commands[0] == "wblab simulate --out out/r.csv"  # the run it draws
    assert jobs["a.png"].printed == "wrote frame\n"
    assert jobs["b.png"].commands == ["wblab animate --phi 5 --out labs/img/b.png"]


def test_a_page_that_drops_a_copied_command_is_an_error(mp, tmp_path):
    for page in mp.PAGES:
        (tmp_path / page).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(ROOT / page, tmp_path / page)
    lab7 = tmp_path / "labs" / "lab7.md"
    cmd = mp.ELSEWHERE["lab7-rootlocus.png"][1]
    lab7.write_text(lab7.read_text(encoding="utf-8").replace(cmd, "wblab design pid"),
                    encoding="utf-8")
    with pytest.raises(SystemExit, match="lab7-rootlocus.png"):
        mp.pictures(tmp_path)


def test_printed_blocks_with_left_out_lines(mp):
    printed = "a\nb\nc\nd\ne\n"
    assert mp.shown_matches("a\nb\n...\ne\n", printed)
    assert mp.shown_matches("...\nc\nd\n", printed)
    assert not mp.shown_matches("a\nc\n", printed)  # without "...", lines must be contiguous
    assert not mp.shown_matches("d\n...\nb\n", printed)  # and in order


def test_outputs_that_differ_from_the_page_fail_the_run(mp, monkeypatch, tmp_path, capsys):
    """``--outputs`` is what CI runs: a page whose printed block no longer matches must end with
    status 1, not only print a diff nobody reads."""
    job = mp.Job("a.png", "labs/x.md", ["wblab params"], printed="F_e = 5.223\n")
    monkeypatch.setattr(mp, "pictures", lambda root=mp.ROOT: {"a.png": job})
    monkeypatch.setattr(mp, "_scratch", lambda: tmp_path)
    monkeypatch.setattr(mp, "run_job", lambda j, cwd: "F_e = 5.223\n")
    assert mp.main(["--outputs"]) == 0
    monkeypatch.setattr(mp, "run_job", lambda j, cwd: "F_e = 1.73\n")
    assert mp.main(["--outputs"]) == 1
    captured = capsys.readouterr()
    assert "-F_e = 5.223" in captured.out and "labs/x.md" in captured.err
    assert mp.main([]) == 0  # without --outputs the printed text is not compared
