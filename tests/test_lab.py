"""`lighting-demo lab`: a lab's stubs lose their points, the package's own functions copied
back earn them all, typical mistakes each lose their exercise's points with a message that
names the function and an input, and a mistake only the sum shows is caught by the renders.

No tolerance is set here: every verdict is formula_bounds' float32 bound (the harness's) or
check_scene's (the oracle's), as the grader uses them.
"""
from __future__ import annotations

import json
import os
import re

import pytest

from lighting_demo.apps import lab
from lighting_demo.cli import main
from lighting_demo.gl.programs import chunk
from lighting_demo.gl.prototypes import signature

PACKAGED = chunk("lighting.glsl")

# Three typical mistakes per exercise: (function, text of the package's definition, replaced
# by, what the mistake is)
MISTAKES = [
    ("ambient", "ka * Ia", "Ia", "k_a left out"),
    ("ambient", "ka * Ia", "ka", "I_a left out"),
    ("ambient", "ka * Ia", "ka + Ia", "a sum for the product"),
    ("f_radatten", "a.z * d * d", "a.z * d", "d for d²"),
    ("f_radatten", "1.0 / max(a.x + a.y * d + a.z * d * d, 1e-6)",
     "a.x + a.y * d + a.z * d * d", "the denominator, not its reciprocal"),
    ("f_radatten", "a.x + a.y * d + a.z * d * d", "a.z + a.y * d + a.x * d * d",
     "the coefficients in reverse"),
    ("f_angatten", "VobjoVlight >= cos_cutoff ? power(VobjoVlight, a_l) : 0.0",
     "power(VobjoVlight, a_l)", "no cone"),
    ("f_angatten", "VobjoVlight >= cos_cutoff", "VobjoVlight > cos_cutoff",
     "the cone's edge left out"),
    ("f_angatten", "power(VobjoVlight, a_l)", "power(acos(VobjoVlight), a_l)",
     "the angle in place of its cosine"),
    ("diffuse", "NoL > 0.0 ? kd * Il * NoL : vec3(0.0)", "kd * Il * NoL", "no gate on N·L"),
    ("diffuse", "kd * Il * NoL", "kd * NoL", "I_l left out"),
    ("diffuse", "NoL > 0.0 ? kd * Il * NoL : vec3(0.0)", "kd * Il * abs(NoL)",
     "lit from both sides"),
    ("reflection_R", "2.0 * dot(N, L) * N - L", "dot(N, L) * N - L", "the factor 2 missing"),
    ("reflection_R", "2.0 * dot(N, L) * N - L", "2.0 * dot(N, L) * N + L", "the sign of L"),
    ("reflection_R", "2.0 * dot(N, L) * N - L", "reflect(L, N)", "GLSL's reflect, which is −R"),
    ("specular_phong", "NoL > 0.0 && VoR > 0.0", "VoR > 0.0", "no gate on N·L"),
    ("specular_phong", "ks * Il * power(VoR, ns)", "ks * power(VoR, ns)", "I_l left out"),
    ("specular_phong", "power(VoR, ns)", "power(NoL, ns)", "N·L in place of V·R"),
    ("halfway_H", "s2 > 1e-12 ? s * inversesqrt(s2) : vec3(0.0)", "s", "not normalised"),
    ("halfway_H", "vec3 s = L + V;", "vec3 s = L - V;", "L − V"),
    ("halfway_H", "s2 > 1e-12 ? s * inversesqrt(s2) : vec3(0.0)", "0.5 * s",
     "the average, not a unit vector"),
    ("specular_blinn", "NoL > 0.0 && NoH > 0.0", "NoH > 0.0", "no gate on N·L"),
    ("specular_blinn", "ks * Il * power(NoH, ns)", "ks * power(NoH, ns)", "I_l left out"),
    ("specular_blinn", "power(NoH, ns)", "power(NoL, ns)", "N·L in place of N·H"),
    ("transmit", "(1.0 - kt) * I_refl + kt * I_trans", "kt * I_refl + (1.0 - kt) * I_trans",
     "k_t on the wrong side"),
    ("transmit", "(1.0 - kt) * I_refl + kt * I_trans", "I_refl + kt * I_trans",
     "the reflected light not weighed"),
    ("transmit", "(1.0 - kt) * I_refl + kt * I_trans", "(1.0 - kt) * I_refl",
     "the transmitted light left out"),
    ("refraction_T", "float ratio = eta_i / eta_r;", "float ratio = eta_r / eta_i;",
     "η_r/η_i for η_i/η_r"),
    ("refraction_T", "- ratio * V :", "- V :", "V not scaled by η_i/η_r"),
    ("refraction_T", "cos2_r >= 0.0 ? (ratio * cos_i - sqrt(cos2_r)) * N - ratio * V : "
     "2.0 * cos_i * N - V", "(ratio * cos_i - sqrt(cos2_r)) * N - ratio * V",
     "no total internal reflection"),
]

def mistaken(name: str, old: str, new: str) -> str:
    """The package's lighting.glsl with `old` replaced by `new` in `name`'s definition."""
    definition = lab.packaged_function(name)
    assert definition.count(old) == 1, f"{old!r} is no longer once in {name}"
    return lab.with_function(PACKAGED, name, definition.replace(old, new))


def solved(text: str, names=lab.EXERCISES) -> str:
    """A lab's lighting.glsl with the package's own definitions of `names` copied back."""
    for name in names:
        text = lab.with_function(text, name, lab.packaged_function(name))
    return text


def first_parameter(name: str) -> str:
    return signature(name).params[0][1]


# -- the functions alone -------------------------------------------------------------------

def test_the_exercises_are_the_lecture_formulas_of_lighting_glsl():
    from lighting_demo.lecture import TABLE
    from lighting_demo.oracle.terms import FORMULAS
    assert all(name in FORMULAS and stage in TABLE for name, stage in lab.EXERCISES.items())
    assert set(FORMULAS) - set(lab.EXERCISES) == {"power", "unit_normal", "shading_normal"}
    # in lighting.glsl's order
    assert sorted(lab.EXERCISES, key=PACKAGED.index) == list(lab.EXERCISES)


@pytest.mark.parametrize("name", lab.EXERCISES)
def test_each_stub_scores_0_and_the_packages_function_copied_back_full(harness, name):
    text = lab.stubbed([name])
    assert lab.stub(name) in text and "TODO" in lab.stub(name)
    # what a guard must do stays in the stub: the grader's inputs hold its hard case
    guards = [line for line in lab.packaged_function(name).splitlines() if "guard:" in line]
    assert all(line in lab.stub(name) for line in guards)
    assert bool(guards) == (name in ("f_radatten", "halfway_H", "refraction_T"))
    assert lab.formula_comment(name) and f"// {lab.formula_comment(name)[:20]}" in text
    passed, output = lab.grade_function(harness, name, text)
    assert not passed
    assert output.startswith("wrong on ") and f"{name}({first_parameter(name)}=" in output
    passed, output = lab.grade_function(harness, name, solved(text, [name]))
    assert passed, output
    assert solved(lab.stubbed(lab.EXERCISES)) == PACKAGED


@pytest.mark.parametrize("name, old, new, mistake", MISTAKES,
                         ids=[f"{m[0]}-{m[3]}" for m in MISTAKES])
def test_a_typical_mistake_loses_the_points_naming_the_function_and_an_input(
        harness, name, old, new, mistake):
    passed, output = lab.grade_function(harness, name, mistaken(name, old, new))
    assert not passed, mistake
    shown = re.search(rf"the first: {name}\((.*?)\) returned (.*?); expected (.*?), within "
                      r"(.*?) \(the float32 bound\)", output)
    assert shown, output
    assert shown[1].startswith(f"{first_parameter(name)}=")
    assert shown[2] != shown[3]


def test_every_exercise_has_three_mistakes():
    assert all(sum(m[0] == name for m in MISTAKES) >= 3 for name in lab.EXERCISES)


def test_a_changed_prototype_fails_its_exercise_and_says_so(harness):
    renamed = lab.packaged_function("diffuse").replace("NoL", "NdotL")
    passed, output = lab.grade_function(harness, "diffuse",
                                        lab.with_function(PACKAGED, "diffuse", renamed))
    assert passed, output   # the same types: the parameters' names are the student's
    for changed in ("vec3 diffuse(vec3 kd, vec3 Il, vec3 NoL)",
                    "float diffuse(vec3 kd, vec3 Il, float NoL)",
                    "vec3 diffuse_(vec3 kd, vec3 Il, float NoL)"):
        text = PACKAGED.replace("vec3 diffuse(vec3 kd, vec3 Il, float NoL)", changed)
        passed, output = lab.grade_function(harness, "diffuse", text)
        assert not passed, changed
        assert "vec3 diffuse(vec3 kd, vec3 Il, float NoL)" in output and "prototype" in output


# -- lab new -------------------------------------------------------------------------------

@pytest.fixture
def here(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_lab_new_writes_the_lab_and_the_sheet_in_the_chosen_language(here, capsys):
    assert main(["lab", "new", "en", "--lang", "en", "--exercises", "diffuse,reflection_R"]) == 0
    assert main(["lab", "new", "zh"]) == 0
    capsys.readouterr()
    assert sorted(os.listdir("en")) == sorted([lab.STUDENT_FILE, lab.SHEET_FILE, lab.LAB_FILE,
                                                *lab.SCENE_FILES])
    text = (here / "en" / "lighting.glsl").read_text(encoding="utf-8")
    assert text == lab.stubbed(["diffuse", "reflection_R"])
    sheet = (here / "en" / "README.md").read_text(encoding="utf-8")
    assert "Diffuse reflection (Lambert)" in sheet and lab.formula_comment("diffuse") in sheet
    assert "lighting-demo lab grade ." in sheet and "specular_phong" not in sheet
    zh = (here / "zh" / "README.md").read_text(encoding="utf-8")
    assert "漫反射" in zh and all(f"`{name}`" in zh for name in lab.EXERCISES)
    read = lab.read_lab(here / "en")
    assert read.exercises == {"diffuse": 10.0, "reflection_R": 10.0}
    assert [p.name for p in read.scenes] == list(lab.SCENE_FILES)


def test_lab_new_refuses_a_folder_that_holds_anything(here, capsys):
    (here / "mine").mkdir()
    (here / "mine" / "lighting.glsl").write_text("a student's work", encoding="utf-8")
    assert main(["lab", "new", "mine"]) == 2
    err = capsys.readouterr().err
    assert err == ("lighting-demo: error: lab new mine: the folder is not empty; a lab is "
                   "written into a new or empty folder (nothing is written over)\n")
    assert (here / "mine" / "lighting.glsl").read_text(encoding="utf-8") == "a student's work"
    assert main(["lab", "new", "mine2", "--exercises", "diffuse,specular"]) == 2
    assert capsys.readouterr().err.startswith(
        "lighting-demo: error: argument --exercises: \"diffuse,specular\": \"specular\" is not "
        "an exercise; choose from ambient,")
    assert not (here / "mine2").exists()


# -- lab grade -----------------------------------------------------------------------------

def write_lab(folder, exercises=("diffuse",), scenes=()) -> None:
    """A lab of `exercises` and `scenes` (lab new's scene files) in `folder`."""
    assert main(["lab", "new", str(folder), "--exercises", ",".join(exercises)]) == 0
    files = ", ".join(f'"{name}"' for name in scenes)
    (folder / "lab.toml").write_text("[exercises]\n" + "".join(
        f"{name} = 10\n" for name in exercises) + f"[scenes]\npoints = 5\nfiles = [{files}]\n",
        encoding="utf-8")


GRADESCOPE_TOP = {"score", "execution_time", "output", "output_format", "test_output_format",
                  "test_name_format", "visibility", "stdout_visibility", "extra_data", "tests",
                  "leaderboard"}
GRADESCOPE_TEST = {"score", "max_score", "status", "name", "name_format", "number", "output",
                   "output_format", "tags", "visibility", "extra_data"}


def test_the_json_has_gradescopes_fields_and_the_grade_is_the_same_each_time(here, capsys):
    """Gradescope's autograder specification: results.json has `score` (or one per test) and
    `tests`, each with `score`, `max_score`, `name`, `output` (and `status` passed/failed)."""
    write_lab(here / "lab", ("diffuse", "transmit"))
    (here / "lab" / "lighting.glsl").write_text(solved(lab.stubbed(["diffuse", "transmit"]),
                                                       ["transmit"]), encoding="utf-8")
    capsys.readouterr()
    runs = []
    for k in range(2):
        assert main(["lab", "grade", "lab", "--json", f"r{k}.json", "--html", f"r{k}.html"]) == 1
        runs.append((capsys.readouterr().out.replace(f"r{k}.", "r."),
                     (here / f"r{k}.json").read_bytes(), (here / f"r{k}.html").read_bytes()))
    assert runs[0] == runs[1]
    data = json.loads(runs[0][1])
    assert set(data) <= GRADESCOPE_TOP and {"score", "tests"} <= set(data)
    assert [t["name"] for t in data["tests"]] == ["diffuse", "transmit"]
    for test in data["tests"]:
        assert set(test) <= GRADESCOPE_TEST and {"name", "score", "max_score", "output"} <= set(test)
        assert isinstance(test["score"], float) and isinstance(test["max_score"], float)
        assert test["status"] in ("passed", "failed")
    assert [(t["score"], t["max_score"], t["status"]) for t in data["tests"]] == [
        (0.0, 10.0, "failed"), (10.0, 10.0, "passed")]
    assert data["score"] == 10.0
    assert runs[0][0].splitlines()[-1] == "score: 10 of 20 points"


def test_a_compile_error_names_the_students_file_and_line_in_one_message(here, capsys):
    write_lab(here / "lab", ("diffuse", "transmit"))   # ambient, not an exercise, breaks it
    glsl = here / "lab" / "lighting.glsl"
    text = glsl.read_text(encoding="utf-8")
    line = text[:text.index("return ka * Ia;")].count("\n") + 1
    glsl.write_text(text.replace("return ka * Ia;", "return ka * Ib;"), encoding="utf-8")
    capsys.readouterr()
    assert main(["lab", "grade", "lab", "--json", "r.json"]) == 1
    message = (f"{os.path.join('lab', 'lighting.glsl')}: line {line}: GLSL compile error: "
               "`Ib' undeclared")
    data = json.loads((here / "r.json").read_text(encoding="utf-8"))
    assert [t["output"] for t in data["tests"]] == [message, message]
    assert data["score"] == 0


@pytest.mark.parametrize("toml, says", [
    ("[exercises]\ndiffuse = -1\n", "lab/lab.toml: exercises.diffuse: must be a number of "
                                    "points in [0, 1000], got -1"),
    ("[exercises]\nspecular = 10\n", "lab/lab.toml: exercises.specular: not an exercise"),
    ("[exercises]\n", "lab/lab.toml: exercises: must be a table of function = points"),
    ("[exercises]\ndiffuse = 1\n[scenes]\nfiles = \"a.toml\"\n",
     "lab/lab.toml: scenes.files: must be a list of file names, got \"a.toml\""),
    ("[exercises]\ndiffuse = 1\n[scenes]\nfiles = [\"missing.toml\"]\n",
     "lab/missing.toml: <file>: no such file"),
    ("exercises = [\n", "lab/lab.toml: <toml>: invalid TOML"),
    ("[exercises]\nilluminate = 1\n", "lab/lab.toml: exercises.illuminate: is graded by the "
                                      "scenes, and scenes.files names none"),
])
def test_a_mistake_in_lab_toml_is_one_line_exit_2_and_nothing_written(here, capsys, toml, says):
    write_lab(here / "lab")
    (here / "lab" / "lab.toml").write_text(toml, encoding="utf-8")
    capsys.readouterr()
    assert main(["lab", "grade", "lab", "--json", "r.json"]) == 2
    out, err = capsys.readouterr()
    assert err.startswith(f"lighting-demo: error: {says}") and err.count("\n") == 1, err
    assert out == "" and not (here / "r.json").exists()


@pytest.mark.slow
def test_the_packages_own_functions_earn_full_marks_with_the_labs_scenes(here, capsys):
    assert main(["lab", "new", "lab"]) == 0
    glsl = here / "lab" / "lighting.glsl"
    glsl.write_text(solved(glsl.read_text(encoding="utf-8")), encoding="utf-8")
    capsys.readouterr()
    assert main(["lab", "grade", "lab", "--json", "r.json"]) == 0
    data = json.loads((here / "r.json").read_text(encoding="utf-8"))
    assert [t["name"] for t in data["tests"]] == [*lab.EXERCISES, "scene phong.toml",
                                                  "scene blinn.toml", "scene glass.toml"]
    assert all(t["status"] == "passed" for t in data["tests"]) and data["score"] == 130.0


@pytest.mark.slow
def test_the_sums_stub_scores_0_and_the_packages_illuminate_full(here, capsys):
    assert main(["lab", "new", "lab", "--exercises", f"diffuse,{lab.SUM}"]) == 0
    stub = (here / "lab" / lab.SUM_FILE).read_text(encoding="utf-8")
    assert stub == lab.stubbed([lab.SUM], lab.SUM_FILE) and lab.stub(lab.SUM) in stub
    assert "#if MAX_SPOT_LIGHTS > 0" in lab.stub(lab.SUM)   # what the sum may call
    (here / "lab" / "lighting.glsl").write_text(PACKAGED, encoding="utf-8")
    (here / "lab" / "lab.toml").write_text(f"[exercises]\ndiffuse = 10\n{lab.SUM} = 10\n"
                                           "[scenes]\nfiles = [\"phong.toml\"]\n",
                                           encoding="utf-8")
    capsys.readouterr()
    assert main(["lab", "grade", "lab"]) == 1
    assert capsys.readouterr().out.endswith("score: 10 of 30 points\n")
    (here / "lab" / lab.SUM_FILE).write_text(chunk(lab.SUM_FILE), encoding="utf-8")
    assert main(["lab", "grade", "lab"]) == 0
    out = capsys.readouterr().out
    assert f"\n{lab.SUM}: 10/10: every scene within the bound\n" in out
    assert out.endswith("score: 30 of 30 points\n")


# A mistake in the sum over the lights (illuminate.glsl), with every function right: only the
# renders show it, at the stage it first changes
SUM_MISTAKES = [
    ("I += point_light(i, P, N, V);", "I += 2.0 * point_light(i, P, N, V);", "diffuse"),
    ("vec3 I = vec3(0.0);\n    if (STAGE_DIFFUSE",
     "vec3 I = ambient(u_ka, u_Ia);\n    if (STAGE_DIFFUSE", "diffuse"),   # no light before
]


@pytest.mark.slow
@pytest.mark.parametrize("old, new, stage", SUM_MISTAKES, ids=["light-twice", "ambient-per-light"])
def test_a_mistake_only_the_sum_shows_is_caught_by_the_renders(here, capsys, old, new, stage):
    write_lab(here / "lab", ("diffuse", lab.SUM), scenes=("phong.toml",))
    (here / "lab" / "lighting.glsl").write_text(PACKAGED, encoding="utf-8")
    illuminate = chunk("illuminate.glsl")
    assert illuminate.count(old) == 1
    (here / "lab" / "illuminate.glsl").write_text(illuminate.replace(old, new), encoding="utf-8")
    capsys.readouterr()
    assert main(["lab", "grade", "lab", "--html", "r.html"]) == 1
    out = capsys.readouterr().out
    assert "diffuse: 10/10: within the float32 bound" in out
    verdict = f"NOT within the bound: the difference appears when the stage `{stage}` is added"
    assert f"\nilluminate: 0/10: scene phong.toml: {verdict}" in out
    assert f"\nscene phong.toml: 0/5: {verdict}" in out
    assert out.endswith("score: 10 of 25 points\n")
    assert "data:image/png;base64," in (here / "r.html").read_text(encoding="utf-8")


def test_a_teachers_lab_grades_by_its_own_lab_toml_and_hidden_scenes(here, capsys):
    """--lab: the teacher's exercises and points, whatever the submission's lab.toml says;
    --scenes: a scene the students never saw, worth [scenes] points."""
    write_lab(here / "teacher", ("diffuse", "transmit"))
    write_lab(here / "student", ("diffuse",))
    (here / "student" / "lab.toml").write_text("[exercises]\ndiffuse = 1000\n", encoding="utf-8")
    (here / "student" / "lighting.glsl").write_text(mistaken("transmit", "kt * I_trans", "I_trans"),
                                                    encoding="utf-8")
    (here / "hidden.toml").write_text(lab.lab_scenes()["phong.toml"], encoding="utf-8")
    capsys.readouterr()
    assert main(["lab", "grade", "student", "--lab", "teacher", "--json", "r.json"]) == 1
    data = json.loads((here / "r.json").read_text(encoding="utf-8"))
    assert [(t["name"], t["score"], t["max_score"]) for t in data["tests"]] == [
        ("diffuse", 10.0, 10.0), ("transmit", 0.0, 10.0)]
    assert main(["lab", "grade", "teacher", "--scenes", "hidden.toml", "--json", "r.json"]) == 1
    data = json.loads((here / "r.json").read_text(encoding="utf-8"))
    assert [(t["name"], t["max_score"]) for t in data["tests"]][-1] == ("scene hidden.toml", 5.0)


def test_hidden_scenes_of_one_file_name_are_told_apart_by_their_folders(here, capsys):
    write_lab(here / "lab", ("diffuse",))
    for folder in ("a", "b"):
        (here / "hidden" / folder).mkdir(parents=True)
        (here / "hidden" / folder / "phong.toml").write_text(lab.lab_scenes()["phong.toml"],
                                                            encoding="utf-8")
    capsys.readouterr()
    main(["lab", "grade", "lab", "--scenes", "hidden/a/phong.toml", "hidden/b/phong.toml",
          "--json", "r.json"])
    names = [t["name"] for t in json.loads((here / "r.json").read_text())["tests"]]
    assert names[-2:] == ["scene a/phong.toml", "scene b/phong.toml"]
    assert lab.scene_names(["x/phong.toml", "y/other.toml"]) == ["scene phong.toml",
                                                                  "scene other.toml"]


# Submissions that must not stop a class's grading: (folder, how lighting.glsl is made, the
# CSV's outcome, what its detail says)
BAD = [
    # s.x stops growing at 2^24: endless, but llvmpipe ends a shader's loop after 65535
    # iterations (s.yz keeps each one busy); run on every input and at every pixel of each
    # stage set, that takes minutes
    ("loop", lambda text: text.replace("return ka * Ia;", "vec3 s = ka; while (s.x >= 0.0) "
                                       "{ s.x += 1.0; s.yz = sin(s.yz + s.x); } return s * Ia;"),
     "timed out", "stopped after 8 s"),
    ("crash", lambda text: text.replace("return ka * Ia;", "float big[200000000]; "
                                        "big[int(ka.x)] = 1.0; return ka * Ia * big[int(Ia.x)];"),
     "crashed", "the grading process died of SIG"),
    ("huge", lambda text: text + "\n// " + "x" * (10 << 20) + "\n", "graded",
     "bytes; a shader file of a submission has at most 1,048,576"),
    ("outside", lambda text: '#include "../../secret.glsl"\n' + text, "graded",
     "names a file outside"),
]


@pytest.mark.slow
def test_grade_all_gives_each_bad_submission_its_line_and_goes_on(here, capsys):
    write_lab(here / "teacher", ("ambient", "diffuse"), scenes=("phong.toml",))
    (here / "class").mkdir()
    for name, make, _, _ in [("right", lambda text: text, "", ""), *BAD]:
        write_lab(here / "class" / name, ("diffuse",))
        (here / "class" / name / "lighting.glsl").write_text(make(PACKAGED), encoding="utf-8")
    (here / "secret.glsl").write_text("// the teacher's\n", encoding="utf-8")
    capsys.readouterr()
    status = main(["lab", "grade-all", "class", "--lab", "teacher", "--csv", "grades.csv",
                   "--jobs", "2", "--time-limit", "8"])
    out = capsys.readouterr().out
    assert status == 1
    assert out == ("wrote grades.csv: 5 submissions, 3 graded (1 full marks), 2 not (lab.toml "
                   f"of {here / 'teacher'})\n")
    import csv
    rows = {row["submission"]: row for row in csv.DictReader(open(here / "grades.csv"))}
    assert sorted(rows) == sorted(["right", *(b[0] for b in BAD)])
    assert (rows["right"]["score"], rows["right"]["max_score"], rows["right"]["outcome"]) == \
        ("25", "25", "graded")
    for name, _, outcome, says in BAD:
        assert rows[name]["outcome"] == outcome and says in rows[name]["detail"], rows[name]
        assert rows[name]["score"] == "0" and rows[name]["max_score"] == "25"


@pytest.mark.slow
def test_ctrl_c_stops_grade_all_at_once_with_its_children(here):
    """SIGINT to the batch while a child grades an endless loop: the batch kills the child
    (in a session of its own, it gets no SIGINT) and exits 130 long before the time limit."""
    import signal
    import subprocess
    import sys
    import time
    (here / "class").mkdir()
    write_lab(here / "class" / "loop", ("ambient",), scenes=("phong.toml",))
    (here / "class" / "loop" / "lighting.glsl").write_text(BAD[0][1](PACKAGED), encoding="utf-8")
    batch = subprocess.Popen([sys.executable, "-m", "lighting_demo.cli", "lab", "grade-all",
                              "class", "--lab", "class/loop", "--csv", "grades.csv",
                              "--time-limit", "100"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    time.sleep(4)   # the child is in the loop by now (in ambient's 10,000 inputs)
    start = time.monotonic()
    batch.send_signal(signal.SIGINT)
    _, err = batch.communicate(timeout=30)
    assert (batch.returncode, err) == (130, b"lighting-demo: interrupted\n")
    assert time.monotonic() - start < 10 and not (here / "grades.csv").exists()
    time.sleep(0.5)   # SIGKILL delivered; the child's exit reaped by init
    child = subprocess.run(["pgrep", "-f", f"lab grade {here / 'class' / 'loop'}"],
                           capture_output=True)
    assert child.returncode == 1, child.stdout   # no process grading it is left


@pytest.mark.slow
def test_a_child_being_started_when_ctrl_c_comes_is_killed_too(here, monkeypatch):
    """SIGINT while a worker is inside Popen (slowed here to a second): the child it starts
    is killed at once, not left to run its endless loop to the time limit."""
    import signal
    import subprocess
    import threading
    import time
    from lighting_demo.apps import lab_batch
    (here / "class").mkdir()
    write_lab(here / "class" / "loop", ("ambient",), scenes=("phong.toml",))
    (here / "class" / "loop" / "lighting.glsl").write_text(BAD[0][1](PACKAGED), encoding="utf-8")
    started, real = [], subprocess.Popen

    def slow(*args, **options):
        time.sleep(1.0)
        started.append(real(*args, **options))
        return started[-1]
    monkeypatch.setattr(subprocess, "Popen", slow)
    # Python's own SIGINT handler, whatever an earlier test in this process left
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT)).start()
    begun = time.monotonic()
    try:
        with pytest.raises(KeyboardInterrupt):
            lab_batch.grade_all("class", csv_out="grades.csv", lab_folder="class/loop",
                                time_limit=30, progress=False)
    finally:
        signal.signal(signal.SIGINT, previous)
    assert time.monotonic() - begun < 10, "the batch ends long before the child's limit"
    assert len(started) == 1 and started[0].wait(timeout=5) == -signal.SIGKILL
    assert not (here / "grades.csv").exists()


@pytest.mark.parametrize("words, says", [
    (["lab", "grade", "missing"], "lab grade missing: no such folder"),
    (["lab", "grade", "afile"], "lab grade afile: is not a folder"),
    (["lab", "grade", "lab", "--lab", "missing"], "--lab missing: no such folder"),
    (["lab", "grade", "lab", "--json", "lab"], "--json lab: is a folder; give a file name"),
    (["lab", "grade", "lab", "--html", "r.png"], "--html r.png: the file is HTML; name it *.html"),
    (["lab", "grade", "lab", "--scenes", "missing.toml"], "missing.toml: <file>: no such file"),
    (["lab", "new", "afile"], "lab new afile: exists and is not a folder"),
    (["lab", "grade-all", "missing", "--lab", "lab", "--csv", "g.csv"],
     "lab grade-all missing: no such folder"),
    (["lab", "grade-all", "lab", "--lab", "lab", "--csv", "g.csv", "--jobs", "0"],
     "--jobs 0: must be at least 1"),
    (["lab", "grade-all", "lab", "--lab", "lab", "--csv", "g.csv", "--time-limit", "nan"],
     "--time-limit nan: must be a number of seconds above 0"),
    (["lab", "grade-all", "lab", "--lab", "lab", "--csv", "g.txt"],
     "--csv g.txt: the file is CSV; name it *.csv"),
    # a student's own lab.toml is theirs to change: a class is graded by the teacher's
    (["lab", "grade-all", "lab", "--csv", "g.csv"],
     "the following arguments are required: --lab (see lighting-demo lab grade-all --help)"),
])
def test_a_mistake_in_the_command_is_one_line_exit_2(here, capsys, words, says):
    write_lab(here / "lab")
    (here / "afile").write_text("", encoding="utf-8")
    before = sorted(os.listdir(here))
    capsys.readouterr()
    assert main(words) == 2
    out, err = capsys.readouterr()
    assert (out, err) == ("", f"lighting-demo: error: {says}\n")
    assert sorted(os.listdir(here)) == before


@pytest.mark.parametrize("name", ["../elsewhere.toml", "/etc/hostname", "sub/../../x.toml"])
def test_a_labs_scene_outside_its_folder_is_refused(here, capsys, name):
    """A lab's scenes are files in its folder (a student's lab.toml naming any file on the
    grader's machine would have it read)."""
    write_lab(here / "lab")
    (here / "lab" / "lab.toml").write_text(
        f"[exercises]\ndiffuse = 10\n[scenes]\npoints = 5\nfiles = [{name!r}]\n",
        encoding="utf-8")
    assert main(["lab", "grade", str(here / "lab")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "scenes.files" in err and "without '..'" in err, err


@pytest.mark.parametrize("status, outcome, score", [(2, "refused", None), (1, "crashed", 0.0),
                                                    (-9, "crashed", 0.0)])
def test_a_grading_that_ends_without_results_is_named_by_how_it_ended(here, monkeypatch,
                                                                      status, outcome, score):
    """Refused: the command or the lab said no (exit 2). Crashed: anything else without a
    result (an internal error, a MemoryError under the limit, a signal), scored 0."""
    from lighting_demo.apps import lab_batch
    end = f"import os; os.kill(os.getpid(), {-status})" if status < 0 else \
        f"import sys; print('lighting-demo: some line', file=sys.stderr); sys.exit({status})"
    monkeypatch.setattr(lab_batch, "_CHILD", end + "  # {0}")
    row = lab_batch.grade_one(here, None, 7.0)
    assert (row.outcome, row.score, row.max_score) == (outcome, score, 7.0)
