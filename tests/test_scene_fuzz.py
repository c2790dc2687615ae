"""A fuzz test of the scene loader: random TOML documents and random values in every
field. Only SceneError ever escapes, and it always names the file and a field."""
from __future__ import annotations

from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lighting_demo import SceneError
from lighting_demo.scene import parse_scene

KEYS = {
    "": ["ambient", "render", "camera", "light", "material", "object", "figure", "extra"],
    "render": ["width", "height", "shading", "specular", "viewer", "background", "stages",
               "environment", "display", "exposure", "oops"],
    "camera": ["eye", "target", "up", "fov_y", "near", "far", "fov"],
    "light": ["type", "intensity", "position", "direction", "attenuation", "cutoff", "exponent",
              "colour"],
    "material": ["ka", "kd", "ks", "ns", "kt", "eta", "shine"],
    "object": ["mesh", "material", "translate", "rotate", "scale", "smooth", "fit", "colour"],
}
WORDS = st.sampled_from(["point", "spot", "directional", "phong", "blinn", "gouraud", "flat",
                         "local", "infinite", "sphere", "plane", "m", "scene", "procedural",
                         "ambient", "diffuse", "nowhere.obj", "", "../../etc/passwd"])
SCALARS = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6),
                    st.booleans(), WORDS)
VALUES = st.one_of(SCALARS, st.lists(SCALARS, max_size=4),
                   st.dictionaries(WORDS, SCALARS, max_size=3))


@st.composite
def documents(draw):
    """A dict as tomllib could give: the real sections, with random keys and values."""
    doc = {}
    for key in draw(st.lists(st.sampled_from(KEYS[""]), unique=True, max_size=7)):
        if key in ("render", "camera"):
            doc[key] = {k: draw(VALUES) for k in draw(st.lists(st.sampled_from(KEYS[key]),
                                                               unique=True, max_size=5))}
        elif key in ("light", "object"):
            doc[key] = [{k: draw(VALUES) for k in draw(st.lists(st.sampled_from(KEYS[key]),
                                                                unique=True, max_size=6))}
                        for _ in range(draw(st.integers(0, 3)))]
            if draw(st.booleans()):
                doc[key] = draw(VALUES)    # not even a list of tables
        elif key == "material":
            doc[key] = {draw(WORDS): {k: draw(VALUES) for k in draw(st.lists(
                st.sampled_from(KEYS["material"]), unique=True, max_size=5))}
                for _ in range(draw(st.integers(0, 2)))}
        else:
            doc[key] = draw(VALUES)
    return doc


@settings(max_examples=400, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(documents())
def test_random_documents_load_or_name_a_field(tmp_path_factory, doc):
    try:
        parse_scene(doc, "fuzz.toml", Path(tmp_path_factory.getbasetemp()))
    except SceneError as exc:
        assert exc.source == "fuzz.toml" and exc.field and exc.message
        assert str(exc).startswith("fuzz.toml: ")


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.text(max_size=200))
def test_random_text_is_valid_toml_or_a_located_error(text):
    from lighting_demo.scene import read_toml
    import tempfile
    with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False, encoding="utf-8") as f:
        f.write(text)
    try:
        data = read_toml(Path(f.name))
        assert isinstance(data, dict)
    except SceneError as exc:
        assert exc.field in ("<toml>", "<file>")
    finally:
        Path(f.name).unlink()
