"""The report in a real browser, and the ``facecast eval`` commands end to end."""

import json
import os
import shutil
import subprocess
import sys

import pytest

from facecast.evaluation.limesurvey import write_limesurvey_export
from facecast.evaluation.report import ReportOptions, write_report

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMIUM_ARGS = [
    "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]  # fmt: skip


def run(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "facecast", *map(str, args)], capture_output=True, text=True, cwd=cwd
    )


def test_report_files(tmp_path, study):
    data, paths = write_report(study, tmp_path / "report.html", ReportOptions(n_resamples=200))
    assert [p.name for p in paths] == [
        "report.html", "report.json", "report_tables.csv", "report_jaccard.csv",
    ]  # fmt: skip
    html = (tmp_path / "report.html").read_text()
    assert html.count("<img class='figure'") == len(study.design.types) + 2
    assert "Simulated data." in html and "Table 3 style" in html
    saved = json.loads((tmp_path / "report.json").read_text())
    assert saved["jaccard"][3]["pair"] == ["live", "rendered"]
    assert saved["responses"]["respondents"] == len(study.respondents)
    lines = (tmp_path / "report_jaccard.csv").read_text().splitlines()
    assert lines[0] == "pair,intended,J,ci_low,ci_high" and len(lines) == 1 + 4 * 7
    assert data["bootstrap"]["n_resamples"] == 200
    assert not list(tmp_path.glob(".*tmp"))


@pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed (make test installs it)")
def test_report_opens_in_chromium_with_every_figure(tmp_path, study):
    from playwright.sync_api import sync_playwright

    write_report(study, tmp_path / "report.html", ReportOptions(n_resamples=200))
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1200, "height": 1400})
        page.goto((tmp_path / "report.html").as_uri())
        assert page.title().startswith("facecast study report")
        figures = page.locator("img.figure")
        assert figures.count() == len(study.design.types) + 2
        sizes = page.evaluate(
            "[...document.querySelectorAll('img.figure')].map(i => [i.complete, i.naturalWidth])"
        )
        assert all(done and width > 300 for done, width in sizes)
        assert page.locator("h2", has_text="Generalised Jaccard").count() == 1
        assert page.locator("table").count() > 20
        page.screenshot(path=str(tmp_path / "shot.png"))
        browser.close()
    assert (tmp_path / "shot.png").stat().st_size > 10_000


def test_eval_commands_end_to_end(tmp_path):
    assert run("eval", "design", "-o", tmp_path / "design.json").returncode == 0
    r = run("eval", "survey", tmp_path / "design.json", "-o", tmp_path / "survey.txt")
    assert r.returncode == 0 and "54 video pages" in r.stderr
    assert (tmp_path / "survey.txt").read_bytes().startswith(b"\xef\xbb\xbfclass\ttype/scale")
    r = run(
        "eval",
        "simulate",
        "-d",
        tmp_path / "design.json",
        "-o",
        tmp_path / "resp.csv",
        "--seed",
        "3",
    )
    assert r.returncode == 0
    r = run(
        "eval",
        "import",
        tmp_path / "resp.csv",
        "-d",
        tmp_path / "design.json",
        "-o",
        tmp_path / "study.json",
    )
    assert r.returncode == 0 and "96 respondents (30 complete)" in r.stderr
    r = run("eval", "tables", tmp_path / "study.json")
    assert r.returncode == 0 and "happiness videos, reference (raw)" in r.stdout
    r = run(
        "eval", "report", tmp_path / "resp.csv", "-d", tmp_path / "design.json",
        "-o", tmp_path / "report.html", "--json", "--resamples", "200",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert len(data["jaccard"]) == 4 and "J(live vs rendered) mean" in r.stderr
    assert (tmp_path / "report.html").exists() and (tmp_path / "report_tables.csv").exists()


def test_eval_jaccard_prints_six_decimals(tmp_path):
    ref = "0,0,1,4,12,33\n45,5,0,0,0,0\n46,4,0,0,0,0\n40,6,2,2,0,0\n45,4,0,1,0,0\n43,5,1,1,0,0\n"
    ideal = ",0,1,2,3,4,5\nHap,0,0,0,0,0,50\n" + "".join(
        f"{r},50,0,0,0,0,0\n" for r in ("Ang", "Dis", "Sur", "Fea", "Sad")
    )
    (tmp_path / "ref.csv").write_text(ref)
    (tmp_path / "ideal.csv").write_text(ideal)
    r = run("eval", "jaccard", tmp_path / "ideal.csv", tmp_path / "ref.csv")
    assert r.returncode == 0 and r.stdout.strip() == "0.724138"
    (tmp_path / "bad.csv").write_text("1,2\n3,x\n")
    r = run("eval", "jaccard", tmp_path / "ref.csv", tmp_path / "bad.csv")
    assert r.returncode == 1
    assert (
        r.stderr.strip()
        == f"facecast: error: {tmp_path / 'bad.csv'}, row 2, column '2': 'x' is not a number"
    )
    (tmp_path / "small.csv").write_text("1,2\n3,4\n")
    r = run("eval", "jaccard", tmp_path / "ref.csv", tmp_path / "small.csv")
    assert r.returncode == 1 and "tables differ in shape" in r.stderr


@pytest.mark.parametrize(
    ("edit", "expect"),
    [
        (lambda t: t.replace('"V03[SUR]";', ""), "missing column 'V03[SUR]'"),
        (lambda t: t.replace('"W54"', '"W54";"Q77"', 1), "column 'Q77': unknown column"),
        (lambda t: t.replace(";", ","), "not a ';'-separated LimeSurvey response export"),
    ],
)
def test_eval_import_malformed_is_one_line_exit_1_nothing_written(tmp_path, study, edit, expect):
    design = study.design.save(tmp_path / "design.json")
    export = write_limesurvey_export(study, tmp_path / "resp.csv")
    export.write_text(edit(export.read_text(encoding="utf-8-sig")), encoding="utf-8-sig")
    before = sorted(os.listdir(tmp_path))
    r = run("eval", "import", export, "-d", design, "-o", tmp_path / "study.json")
    assert r.returncode == 1
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and expect in lines[0] and "Traceback" not in r.stderr
    r = run("eval", "report", export, "-d", design, "-o", tmp_path / "report.html")
    assert r.returncode == 1 and expect in r.stderr
    assert sorted(os.listdir(tmp_path)) == before


def test_eval_duplicated_id_and_out_of_range(tmp_path, study):
    design = study.design.save(tmp_path / "design.json")
    export = write_limesurvey_export(study, tmp_path / "resp.csv")
    lines = export.read_bytes().decode("utf-8-sig").split("\r\n")
    dup = [lines[0], lines[1], lines[1], *lines[2:]]
    export.write_bytes("\r\n".join(dup).encode("utf-8-sig"))
    r = run("eval", "import", export, "-d", design, "-o", tmp_path / "s.json")
    assert r.returncode == 1 and "row 3, column 'id': response id '1' appears twice" in r.stderr
    cells = lines[1].split(";")
    cells[5] = '"9"'
    export.write_bytes("\r\n".join([lines[0], ";".join(cells), *lines[2:]]).encode("utf-8-sig"))
    r = run("eval", "import", export, "-d", design, "-o", tmp_path / "s.json")
    assert (
        r.returncode == 1 and "row 2, column 'V01[HAP]': rating '9' is not one of 0..5" in r.stderr
    )
    assert not (tmp_path / "s.json").exists()
