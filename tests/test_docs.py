"""The documentation tells the truth: the site builds, the README stays a front page, and the
commands its tour shows print what it shows."""
from __future__ import annotations

import doctest
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from PIL import Image

from lighting_demo.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
README_MAX_LINES = 250


def blocks(path: Path, language: str) -> list[str]:
    """The fenced ```LANGUAGE blocks of a Markdown file, in order."""
    return re.findall(rf"^```{language}\n(.*?)^```$", path.read_text(encoding="utf-8"),
                      flags=re.MULTILINE | re.DOTALL)


PAGES = [README, *sorted((ROOT / "docs").glob("*.md"))]


def shown_commands(page: Path) -> list[tuple[list[str], list[str]]]:
    """A page's console blocks as (the command's words, the lines it is shown printing)."""
    shown = []
    for block in blocks(page, "console"):
        first, *output = block.splitlines()
        assert first.startswith("$ "), f"a console block starts with its command: {first!r}"
        shown.append((first[2:].split(), output))
    return shown


def tour() -> list[tuple[list[str], list[str]]]:
    return shown_commands(README)


def test_the_site_builds_strictly(tmp_path):
    """`mkdocs build --strict`: every page in the nav, every link and anchor resolves, and
    the performance page includes the bench's own table (from docs/bench/, not a copy)."""
    mkdocs = Path(sys.executable).parent / "mkdocs"
    result = subprocess.run([str(mkdocs), "build", "--strict", "-f", str(ROOT / "mkdocs.yml"),
                             "-d", str(tmp_path / "site")], capture_output=True, text=True,
                            timeout=300, env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert result.returncode == 0, result.stderr
    assert '--8<-- "bench/bench.md"' in (ROOT / "docs" / "performance.md").read_text("utf-8")
    machine = (ROOT / "docs" / "bench" / "bench.md").read_text(encoding="utf-8").splitlines()[0]
    page = (tmp_path / "site" / "performance" / "index.html").read_text(encoding="utf-8")
    assert machine.removesuffix(".") in page
    assert "--8&lt;--" not in page and "--8<--" not in page, "the include was not expanded"


def test_the_readme_is_a_front_page():
    lines = README.read_text(encoding="utf-8").splitlines()
    assert len(lines) <= README_MAX_LINES, f"README.md has {len(lines)} lines"


# The shown commands not run here, and where they are tested instead.
TESTED_ELSEWHERE = {
    "explain": "tests/test_explain.py compares its lines",
    "view": "tests/test_view.py opens the window under Xvfb",
}


def test_every_command_of_the_tour_is_run_somewhere():
    for page in PAGES:
        for words, _ in shown_commands(page):
            command = words[words.index("lighting-demo") + 1]
            assert command in CHECKS or command in TESTED_ELSEWHERE, f"{page.name}: {words}"


def run_shown(words, tmp_path, monkeypatch, capsys) -> tuple[int, list[str]]:
    """Run a shown `lighting-demo ...` in tmp_path (a path into the checkout, such as a
    figure file, is the checkout's), returning its status and printed lines."""
    monkeypatch.chdir(tmp_path)
    args = [str(ROOT / word) if "/" in word and (ROOT / word).exists() else word
            for word in words[1:]]
    status = main(args)
    return status, capsys.readouterr().out.splitlines()


def option(words: list[str], name: str) -> str:
    return words[words.index(name) + 1]


def without_folders(line: str) -> str:
    """A printed line with the folders before lighting_demo/ written as the pages write
    them, `.../`: the checkout's, or an installed package's."""
    return re.sub(r"(?<![\w.])/\S*?/lighting_demo/", ".../lighting_demo/", line)


def check_render(words, shown, printed, tmp_path):
    assert [without_folders(line) for line in printed] == shown
    png = tmp_path / (option(words, "-o") if "-o" in words else "render.png")
    if "--size" in words:
        width, height = (int(x) for x in option(words, "--size").split("x"))
        assert Image.open(png).size == (width, height)
    assert png.is_file()


def check_check(words, shown, printed, tmp_path):
    """The numbers are the GPU's; the stage sets, their verdicts, the stage and term named,
    what is written and the final verdict are the scene's and the shaders'."""
    assert printed[-1] == shown[-1]
    assert printed[0].split(" on ")[0].endswith(shown[0].split(" on ")[0].removeprefix("..."))
    def said(lines):
        kept = []
        for line in lines[1:]:
            if "error/bound median" in line and not line.startswith(" "):   # a stage set
                kept.append((line.split()[0], line.split("  ")[-1].split(":")[0]))
            elif "alone fails:" in line:
                kept.append(line.split(", ")[0])
            elif "each formula there" in line:   # the pixel is the GPU's worst
                kept.append(re.sub(r"--pixel \d+ \d+", "--pixel X Y", line))
            elif not line.startswith(("  at pixel", "  oracle terms")):
                kept.append(without_folders(line))
        return kept
    assert said(printed) == said(shown)
    if "--diff" in words:
        assert (tmp_path / option(words, "--diff")).is_file()


def check_step(words, shown, printed, tmp_path):
    assert printed == shown
    folder = tmp_path / option(words, "-o")
    assert (folder / "steps.html").is_file() and (folder / "contact_sheet.png").is_file()


def check_figures(words, shown, printed, tmp_path):
    assert printed == shown
    assert (tmp_path / option(words, "-o") / "index.md").is_file()


def check_info(words, shown, printed, tmp_path):
    """What info reports is the machine's: the same fields, in the same order."""
    assert [line.split(":")[0] for line in printed] == [line.split(":")[0] for line in shown]


def check_lab(words, shown, printed, tmp_path):
    """lab new's line, and lab grade's: each item's verdict and the score (a stub returns
    0 exactly, and the oracle's values and bounds are float64: the same on every GPU)."""
    assert printed == shown
    if words[2] == "new":
        assert (tmp_path / words[3] / "lab.toml").is_file()


CHECKS = {"render": check_render, "check": check_check, "step": check_step,
          "figures": check_figures, "info": check_info, "lab": check_lab}


def prepare_lab_example():
    """docs/lab.md's lab grade: the lab its lab new makes."""
    new = next(words for words, _ in shown_commands(ROOT / "docs" / "lab.md")
               if words[1:3] == ["lab", "new"])
    assert main(new[1:]) == 0


def prepare_checking_example(tmp_path):
    """docs/checking.md's failing check: its lesson.toml, and copy/, the package's shaders
    with the mistake the page names in reflection_R."""
    (tmp_path / "lesson.toml").write_text(blocks(ROOT / "docs" / "checking.md", "toml")[0],
                                          encoding="utf-8")
    shutil.copytree(ROOT / "shaders", tmp_path / "copy")
    glsl = tmp_path / "copy" / "lighting.glsl"
    text = glsl.read_text(encoding="utf-8")
    assert "return 2.0 * dot(N, L) * N - L;" in text
    glsl.write_text(text.replace("return 2.0 * dot(N, L) * N - L;", "return dot(N, L) * N - L;"),
                    encoding="utf-8")


RUN_HERE = [(page, words, shown) for page in PAGES for words, shown in shown_commands(page)
            if words[0] == "lighting-demo" and words[1] in CHECKS]


@pytest.mark.parametrize("page, words, shown", RUN_HERE,
                         ids=[f"{page.stem}-{words[1]}" for page, words, _ in RUN_HERE])
def test_the_shown_command_prints_what_the_page_shows(page, words, shown, tmp_path,
                                                      monkeypatch, capsys):
    if "lesson.toml" in words:
        prepare_checking_example(tmp_path)
    if words[1:3] == ["lab", "grade"]:
        monkeypatch.chdir(tmp_path)
        prepare_lab_example()
        capsys.readouterr()
    status, printed = run_shown(words, tmp_path, monkeypatch, capsys)
    lost = re.fullmatch(r"score: (\S+) of (\S+) points", shown[-1])
    assert status == (1 if shown[-1] == "NOT within the bound" or lost and lost[1] != lost[2]
                      else 0)
    CHECKS[words[1]](words, shown, printed, tmp_path)


@pytest.mark.parametrize("page", ["README.md", "docs/teaching.md"])
def test_the_python_sessions_shown_print_what_they_show(page, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    sessions = blocks(ROOT / page, "pycon")
    assert sessions
    # the page's sessions are one session; "..." stands for a path, as in console blocks
    runner, names = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS), {}
    for k, text in enumerate(sessions):
        test = doctest.DocTestParser().get_doctest(text, names, f"{page}[{k}]", page, 0)
        runner.run(test, clear_globs=False)
        names = test.globs   # get_doctest ran it on a copy
    assert runner.summarize(verbose=False).failed == 0


def sections(text: str) -> dict[str, str]:
    """A Markdown page's `## heading` sections, by heading."""
    parts = re.split(r"^## (.+)$", text, flags=re.MULTILINE)
    return dict(zip(parts[1::2], parts[2::2]))


def test_every_option_of_every_command_is_documented():
    """`lighting-demo COMMAND --help` lists no option that docs/commands.md does not give in
    COMMAND's own section or, for the options the rendering commands share, in their table."""
    page = sections((ROOT / "docs" / "commands.md").read_text(encoding="utf-8"))
    shared = page["Options shared by the commands that render"]
    parser = build_parser()
    commands = next(a for a in parser._actions if a.dest == "command").choices
    for name, command in commands.items():
        assert name in page, f"docs/commands.md has no section for {name}"
        for action in command._actions:
            for flag in action.option_strings:
                if flag not in ("-h", "--help"):
                    assert f"`{flag}" in page[name] or f"`{flag}" in shared, \
                        f"{name} {flag} is not in docs/commands.md"


def repository_files():
    for top in ("lighting_demo", "shaders", "tests", "benchmarks", "scripts", "docs"):
        yield from (path for path in (ROOT / top).rglob("*") if path.is_file()
                    and "__pycache__" not in path.parts)
    yield README
    yield ROOT / "mkdocs.yml"


def test_no_file_cites_a_document_outside_the_repository():
    """What the code needs from the project's design notes is in docs/design.md; nothing
    cites a file outside the repository, nor an issue of the tracker by number."""
    outside = "DESIGN" + ".md"
    citing = []
    for path in repository_files():
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:   # a PNG, a mesh
            continue
        if outside in text or re.search(r"\b[Ii]ssue \d", text):
            citing.append(str(path.relative_to(ROOT)))
    assert not citing
