"""`lighting_demo.Widget(scene)`: the live view in a notebook, on a server with no display.

Each frame is rendered offscreen by a Renderer (its program cache compiles each variant
once) and streamed to the page by jupyter_rfb. Dragging the picture orbits the camera, the
wheel zooms, `view`'s keys work while it has the focus, and clicking a pixel explains it
beside the picture. The controls below it switch the stages, the shading, the specular model
and the viewer, and set each material's and each light's parameters. What any of these does
is controls.py's, shared with `view`. `widget.scene` is the scene as edited, with the
choices as its [render]: `widget.scene.save("lab.toml")`, and `lighting-demo render
lab.toml` draws the picture shown.

Needs the `notebook` extra: pip install 'lighting_demo[notebook]'.
"""
from __future__ import annotations

import html

import numpy as np

try:
    import ipywidgets
    import jupyter_rfb
except ImportError as missing:   # a plain install: the notebook extra is not there
    raise ImportError(f"lighting_demo.Widget needs the notebook extra ({missing.name} is not "
                      f"installed): pip install 'lighting_demo[notebook]'") from missing

from . import lecture
from .apps.explain import explain_pixel
from .controls import COLOURS, EXPOSURE_STEP, Controls, strength
from .display import ENCODINGS, MAX_EXPOSURE
from .gl.renderer import Renderer
from .images import to_8bit
from .scene import SHADINGS, VIEWERS, Scene, light_keys

CLICK_SLOP = 3      # pixels a button may move between down and up and still be a click
WHEEL_STEP = 100.0  # a browser's pixels of wheel movement per notch, one zoom step
# (label, lowest, highest) of each control; a scene's value beyond them widens the range
MATERIAL_CONTROLS = {"ka": ("k_a", 0, 1), "kd": ("k_d", 0, 1), "ks": ("k_s", 0, 1),
                     "ns": ("n_s", 0, 256), "kt": ("k_t", 0, 1), "eta": ("η", 0.5, 3)}
LIGHT_CONTROLS = {"intensity": ("I_l", 0, 2), "position": ("position", -10, 10),
                  "attenuation": ("a", 0, 1), "cutoff": ("θ_l °", 1, 90),
                  "exponent": ("a_l", 0, 64)}
AXES = "xyz"
# a0 from 0.01: with a1 = a2 = 0 too, f_radatten = 1/a0 would be 1/0
ATTENUATION_LOWEST = (0.01, 0.0, 0.0)


class Widget(jupyter_rfb.RemoteFrameBuffer):
    """The scene, live, with its controls (`widget.panel`, what a notebook shows)."""

    def __init__(self, scene: Scene, width: int | None = None, height: int | None = None, *,
                 shading=None, specular=None, viewer=None, stages=None, encoding=None,
                 exposure=None, backend=None):
        width, height = width or scene.render.width, height or scene.render.height
        super().__init__(css_width=f"{width}px", css_height=f"{height}px", resizable=False)
        self.renderer = Renderer(width, height, backend=backend)
        self.controls = Controls.of(scene, shading=shading, specular=specular, viewer=viewer,
                                    stages=stages, encoding=encoding, exposure=exposure)
        self.shown_size = (width, height)   # the picture's size on the page, in CSS pixels
        self._pressed = None   # where the button went down, while it is down
        self._last = None      # where the pointer was at the last drag event
        self._syncing = False  # while the inputs are set from the controls, not by a hand
        self._inputs: list[tuple[ipywidgets.ValueWidget, callable]] = []
        self.formula = ipywidgets.HTML()
        self.explanation = ipywidgets.HTML("<pre>Click the picture to explain a pixel.</pre>")
        choices = ipywidgets.VBox([self._stage_toggles(), self._choice("shading", SHADINGS),
                                   self._choice("specular", (("Phong V·R", "phong"),
                                                             ("Blinn N·H", "blinn"))),
                                   self._choice("viewer", VIEWERS), self._display()])
        parameters = ipywidgets.Tab([self._material_controls(), self._light_controls()],
                                    titles=("materials", "lights"))
        self.panel = ipywidgets.VBox([
            ipywidgets.HBox([self, self.explanation]), self.formula, choices, parameters])
        self._changed()

    def _repr_mimebundle_(self, **kwargs):   # shown with its controls
        return self.panel._repr_mimebundle_(**kwargs)

    # -- what is drawn ----------------------------------------------------------------------

    @property
    def scene(self) -> Scene:
        """The scene as edited, with this widget's size and choices as its [render]."""
        return self.controls.scene_file(self.renderer.width, self.renderer.height)

    def get_frame(self) -> np.ndarray:
        return to_8bit(self.renderer.render_features(self.controls.scene,
                                                     self.controls.features),
                       self.controls.display)

    def explain(self, column: int, row: int) -> list[str]:
        """`lighting-demo explain`'s lines for pixel (column, row) of the picture shown."""
        return explain_pixel(self.renderer, self.controls.scene, self.controls.features,
                             column, row)

    def close(self, *args, **kwargs) -> None:
        super().close(*args, **kwargs)
        self.renderer.release()

    # -- events from the page ---------------------------------------------------------------

    def handle_event(self, event: dict) -> None:
        kind = event["type"]
        if kind == "resize":
            self.shown_size = (event["width"], event["height"])
        elif kind == "pointer_down" and event["button"] == 1:
            self._pressed = self._last = (event["x"], event["y"])
        elif kind == "pointer_move" and self._last is not None and 1 in event["buttons"]:
            x, y = event["x"], event["y"]
            self.controls.orbit(x - self._last[0], self._last[1] - y)   # the page's y is down
            self._last = (x, y)
            self._changed()
        elif kind == "pointer_up" and self._pressed is not None:
            x, y = event["x"], event["y"]
            if abs(x - self._pressed[0]) + abs(y - self._pressed[1]) <= CLICK_SLOP:
                self._explain_click(x, y)
            self._pressed = self._last = None
        elif kind == "wheel":
            # the page's dy is positive turned toward you: farther, as in view
            self.controls.zoom(-event["dy"] / WHEEL_STEP)
            self._changed()
        elif kind == "key_down" and self.controls.key(event["key"]):
            self._changed()

    def _explain_click(self, x: float, y: float) -> None:
        width, height = self.renderer.width, self.renderer.height
        column = min(width - 1, max(0, int(x * width / self.shown_size[0])))
        row = min(height - 1, max(0, int(y * height / self.shown_size[1])))
        self.explanation.value = "<pre>" + html.escape("\n".join(self.explain(column, row))) \
            + "</pre>"

    def _changed(self) -> None:
        """After any change: the inputs show the controls' state, the sum, and a new frame."""
        self._syncing = True
        try:
            for control, current in self._inputs:
                control.value = current()
        finally:
            self._syncing = False
        controls = self.controls
        self.formula.value = (f"<b>{html.escape(controls.formula)}</b><br>"
                              f"{controls.shading} shading, {controls.specular} specular, "
                              f"{controls.viewer} viewer; {html.escape(controls.light_label)}; "
                              f"{html.escape(controls.display.label())}")
        self.request_draw()

    # -- the controls -----------------------------------------------------------------------

    def _input(self, control, current, apply):
        """Keep `control` showing current(); a change by hand calls apply(value)."""
        def changed(change):
            if not self._syncing:
                apply(change["new"])
                self._changed()
        control.observe(changed, names="value")
        self._inputs.append((control, current))
        return control

    def _stage_toggles(self) -> ipywidgets.HBox:
        def toggle(stage):
            return self._input(
                ipywidgets.ToggleButton(description=stage, tooltip=f"key "
                                        f"{lecture.STAGES.index(stage) + 1}"),
                lambda: stage in self.controls.stages,
                lambda on: self.controls.set_stage(stage, on))
        return ipywidgets.HBox([toggle(stage) for stage in lecture.STAGES])

    def _choice(self, choice: str, options) -> ipywidgets.ToggleButtons:
        return self._input(ipywidgets.ToggleButtons(options=options, description=choice),
                           lambda: getattr(self.controls, choice),
                           lambda value: self.controls.choose(choice, value))

    def _display(self) -> ipywidgets.HBox:
        """The display transform (display.py): linear or sRGB, and the exposure."""
        encoding = self._input(
            ipywidgets.ToggleButtons(options=ENCODINGS, description="display"),
            lambda: self.controls.display.encoding,
            lambda value: self.controls.set_display(encoding=value))
        exposure = self._input(
            ipywidgets.FloatSlider(value=self.controls.display.exposure, min=-MAX_EXPOSURE,
                                   max=MAX_EXPOSURE, step=EXPOSURE_STEP, description="exposure",
                                   readout_format="+.1f"),
            lambda: self.controls.display.exposure,
            lambda value: self.controls.set_display(exposure=value))
        return ipywidgets.HBox([encoding, exposure])

    def _material_controls(self) -> ipywidgets.Accordion:
        boxes = []
        for name in self.controls.scene.materials:
            def slider(quantity, name=name):
                label, low, high = MATERIAL_CONTROLS[quantity]
                current = lambda: _shown(self.controls.scene.materials[name], quantity)
                return self._input(_slider(label, low, high, current()), current,
                                   lambda v: self.controls.set_material(name, quantity, v))
            boxes.append(ipywidgets.VBox([slider(q) for q in MATERIAL_CONTROLS]))
        return ipywidgets.Accordion(boxes, titles=tuple(self.controls.scene.materials))

    def _light_controls(self) -> ipywidgets.Accordion:
        boxes = []
        for index, light in enumerate(self.controls.scene.lights):
            sliders = []
            for quantity in LIGHT_CONTROLS:
                if quantity not in light_keys(light.type):
                    continue
                label, low, high = LIGHT_CONTROLS[quantity]
                if quantity in ("position", "attenuation"):
                    for axis in range(3):
                        lowest = ATTENUATION_LOWEST[axis] if quantity == "attenuation" else low
                        sliders.append(self._component(index, quantity, axis, label, lowest,
                                                       high))
                    continue
                current = lambda q=quantity, i=index: _shown(self.controls.scene.lights[i], q)
                sliders.append(self._input(
                    _slider(label, low, high, current()), current,
                    lambda v, q=quantity, i=index: self.controls.set_light(i, q, v)))
            boxes.append(ipywidgets.VBox(sliders))
        titles = tuple(f"light {i + 1}: {light.type}"
                       for i, light in enumerate(self.controls.scene.lights))
        return ipywidgets.Accordion(boxes, titles=titles)

    def _component(self, index, quantity, axis, label, low, high):
        """A slider for one component of a light's position or attenuation."""
        def current():
            return getattr(self.controls.scene.lights[index], quantity)[axis]

        def apply(value):
            vector = list(getattr(self.controls.scene.lights[index], quantity))
            vector[axis] = value
            self.controls.set_light(index, quantity, vector)
        name = f"{label} {AXES[axis]}" if quantity == "position" else f"{label}{axis}"
        return self._input(_slider(name, low, high, current()), current, apply)


def _shown(record, quantity: str) -> float:
    """What a control shows of a material's or a light's quantity (a colour's strength)."""
    value = getattr(record, quantity)
    return strength(value) if quantity in COLOURS else value


def _slider(label: str, low: float, high: float, value: float) -> ipywidgets.FloatSlider:
    return ipywidgets.FloatSlider(value=value, min=min(low, value), max=max(high, value),
                                  step=(high - low) / 200, description=label,
                                  readout_format=".3g")
