"""The lecture's wording, in one place: a table with one row per stage, and the quantities
of the lighting sum at a surface point and of each light, in the lecture's notation.

A row gives the stage's name (as scene files, --stages and Features spell it), its name in
the lecture's Chinese and in English, its formula as a slide shows it (in plain text, and in
matplotlib's mathtext, TeX's notation, to be typeset: tests/test_step.py holds the two to the
same symbols in the same order), its piece of the sum
I = ambient + Σ_l (factors) [the light's terms], and the oracle's name for what it adds. The
step page, the view's title, explain and check read them here, and the table's order is the
lecture's: adding a stage is adding its row. The shaders and oracle/terms.py write the same
formulas in their comments: they are the two sides that the check compares, each in its own
words.
"""
from __future__ import annotations

from dataclasses import dataclass

AMBIENT = "k_a I_a"
DIFFUSE = "k_d I_l (N·L)"
REFLECTION_R = "R = (2 N·L) N − L"
HALFWAY_H = "H = (L + V)/‖L + V‖"
# S_l in k_s I_l S_l, by specular model, and the vector it is formed with
SPECULAR_SHAPES = {"phong": ("(V·R)^n_s", REFLECTION_R), "blinn": ("(N·H)^n_s", HALFWAY_H)}
SPECULAR_SHAPES_TEX = {"phong": (r"(V \cdot R)^{n_s}", r"R = (2\,N \cdot L)\,N - L"),
                       "blinn": (r"(N \cdot H)^{n_s}", r"H = (L + V)/\|L + V\|")}
BLEND = "I = (1 − k_t) I_refl + k_t I_trans"
REFRACTION_T = "T = ((η_i/η_r) cos θ_i − cos θ_r) N − (η_i/η_r) V"


def specular_term(shape: str = "S_l") -> str:
    """The specular term with its S_l written as `shape`."""
    return f"k_s I_l {shape}"


def specular_formula(model: str, viewer: str | None, tex: bool = False) -> str:
    """The specular slide's formula: Phong's or Blinn's S_l, and the V it uses; in mathtext
    where `tex`."""
    if tex:
        shape, vector = SPECULAR_SHAPES_TEX[model]
        seen = "$V = (0, 0, 1)$" if viewer == "infinite" else "$V$ toward the eye"
        return f"$I = k_s I_l\\,{shape}$, ${vector}$;  {seen}"
    shape, vector = SPECULAR_SHAPES[model]
    seen = "V = (0, 0, 1)" if viewer == "infinite" else "V toward the eye"
    return f"I = {specular_term(shape)}, {vector};  {seen}"


# At a surface point, by the oracle's names for them, as the lecture writes them.
SURFACE_QUANTITIES = {"P": "P (eye space)", "N": "N", "V": "V", "ambient": f"ambient = {AMBIENT}"}
# Of each light, by the oracle's names ("light[0] (point).NoL"), in the order they are formed.
LIGHT_QUANTITIES = {
    "L": "L",
    "d": "d = ‖P_source − P‖",
    "f_radatten": "f_radatten = 1/(a0 + a1 d + a2 d²)",
    "VobjoVlight": "V_obj·V_light",
    "f_angatten": "f_angatten = (V_obj·V_light)^a_l",
    "NoL": "N·L",
    "diffuse": f"diffuse = {DIFFUSE}",
    "R": REFLECTION_R,
    "VoR": "V·R",
    "H": HALFWAY_H,
    "NoH": "N·H",
    "specular": f"specular = {specular_term()}",
    "I": "f_radatten f_angatten [diffuse + specular]",   # this light's share of the sum
}


@dataclass(frozen=True)
class Stage:
    name: str                  # as scene files, --stages and the shaders' STAGE_* spell it
    zh: str                    # the lecture's name for it
    en: str
    formula: str | None        # as its slide shows it (specular: specular_formula())
    tex: str | None            # the same in mathtext, typeset on the slide
    in_sum: str | None         # its term or factor in I (specular: the model's
                               # specular_term(); None: outside the sum)
    oracle_term: str           # the oracle's name for what it adds (a light's:
                               # "light[0] (point).specular"), or for the formula it applies
    per_light: bool = False    # a term or factor of each light's share
    # what else it is the first stage to use: a mistake there shows first where it is added
    # (a wrong normal matrix is named diffuse, a spot's lost f_radatten angular)
    first_used: str | None = None


TABLE = {stage.name: stage for stage in (
    Stage("ambient", "环境光", "Ambient light", f"I = {AMBIENT}", r"$I = k_a I_a$",
          in_sum=AMBIENT, oracle_term="ambient"),
    Stage("diffuse", "漫反射", "Diffuse reflection (Lambert)", f"I = {DIFFUSE}",
          r"$I = k_d I_l\,(N \cdot L)$",
          in_sum=DIFFUSE, oracle_term="diffuse", per_light=True, first_used=(
              "diffuse is the first stage to use N and L and to vary across a triangle: a "
              "wrong normal (the normal matrix, its interpolation), L or interpolation of the "
              "shading shows here first too")),
    Stage("specular", "镜面反射", "Specular reflection", None, None,
          in_sum=None, oracle_term="specular", per_light=True),
    Stage("radial", "辐射强度衰减", "Radial attenuation", "f_radatten(d) = 1 / (a0 + a1 d + a2 d²)",
          r"$f_{\mathrm{radatten}}(d) = 1\,/\,(a_0 + a_1 d + a_2 d^2)$",
          in_sum="f_radatten", oracle_term="f_radatten", per_light=True),
    Stage("angular", "角强度衰减", "Angular attenuation",
          LIGHT_QUANTITIES["f_angatten"] + " if V_obj·V_light ≥ cos θ_l, else 0",
          r"$f_{\mathrm{angatten}} = (V_{\mathrm{obj}} \cdot V_{\mathrm{light}})^{a_l}$ if "
          r"$V_{\mathrm{obj}} \cdot V_{\mathrm{light}} \geq \cos\theta_l$, else 0",
          in_sum="f_angatten", oracle_term="f_angatten", per_light=True, first_used=(
              "with the angular stage off a spotlight lights as a point light: its own code "
              "runs first here, its f_radatten too")),
    Stage("transparency", "透射", "Transparency", BLEND,
          r"$I = (1 - k_t)\,I_{\mathrm{refl}} + k_t\,I_{\mathrm{trans}}$",
          in_sum=None, oracle_term="transmit"),
    Stage("refraction", "折射", "Refraction", f"{REFRACTION_T},  sin θ_r = (η_i/η_r) sin θ_i",
          r"$T = ((\eta_i/\eta_r)\cos\theta_i - \cos\theta_r)\,N - (\eta_i/\eta_r)\,V$,  "
          r"$\sin\theta_r = (\eta_i/\eta_r)\sin\theta_i$",
          in_sum=None, oracle_term="refraction_T"),
)}
STAGES = tuple(TABLE)   # in lecture order
