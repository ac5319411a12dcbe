"""Feeds a moderngl-window window's input to ImGui through ImGui's event queue.

ImGui 1.87 and newer take input as events (``io.add_mouse_pos_event``, ``add_key_event``, ...),
queued and replayed in order at the next ``imgui.new_frame()``, so a press and a release between
two frames are both seen. moderngl-window reports keys as its backend's key codes; `ImGuiInput`
maps them to ImGui keys by name (``keys.A`` -> ``imgui.Key.a``), so it works with any backend.
"""

from __future__ import annotations

from typing import Any

from imgui_bundle import imgui

# moderngl-window key name -> ImGui key name, for the keys both know besides letters and digits.
_NAMED_KEYS = {
    "TAB": "tab", "LEFT": "left_arrow", "RIGHT": "right_arrow", "UP": "up_arrow",
    "DOWN": "down_arrow", "PAGE_UP": "page_up", "PAGE_DOWN": "page_down", "HOME": "home",
    "END": "end", "INSERT": "insert", "DELETE": "delete", "BACKSPACE": "backspace",
    "SPACE": "space", "ENTER": "enter", "ESCAPE": "escape", "COMMA": "comma", "MINUS": "minus",
    "PERIOD": "period", "SLASH": "slash", "SEMICOLON": "semicolon", "EQUAL": "equal",
    "LEFT_BRACKET": "left_bracket", "RIGHT_BRACKET": "right_bracket", "BACKSLASH": "backslash",
    "CAPS_LOCK": "caps_lock", "LEFT_SHIFT": "left_shift", "RIGHT_SHIFT": "right_shift",
    "LEFT_CTRL": "left_ctrl", "RIGHT_CTRL": "right_ctrl",
    **{f"F{i}": f"f{i}" for i in range(1, 13)},
    **{f"NUMBER_{i}": f"_{i}" for i in range(10)},
    **{f"NUMPAD_{i}": f"keypad{i}" for i in range(10)},
    **{chr(c): chr(c).lower() for c in range(ord("A"), ord("Z") + 1)},
}


def key_codes(keys: Any) -> dict[Any, str]:
    """A backend's key code -> moderngl-window key name (only names with distinct codes)."""
    codes: dict[Any, str] = {}
    for name in _NAMED_KEYS:
        code = getattr(keys, name, None)
        if code is not None and code != "undefined":
            codes.setdefault(code, name)
    return codes


class ImGuiInput:
    """Translates one window's events into input events of one ImGui context.

    Args:
        keys: the window's key-code class (``wnd.keys``).
        mouse: the window's mouse-button constants (``wnd.mouse``: left, right, middle).
        context: the ImGui context the events go to (several may exist in one process).
    """

    def __init__(self, keys: Any, mouse: Any, context: Any):
        self.keys = keys
        self.context = context
        self._key_map = {code: getattr(imgui.Key, _NAMED_KEYS[name])
                         for code, name in key_codes(keys).items()}
        self._buttons = {mouse.left: 0, mouse.right: 1, mouse.middle: 2}

    @property
    def io(self) -> Any:
        """The IO of this input's ImGui context, which it makes the current one."""
        imgui.set_current_context(self.context)
        return imgui.get_io()

    def resize(self, window_size: tuple[int, int], buffer_size: tuple[int, int]) -> None:
        """Set the display size (window units) and the framebuffer scale (pixels per unit)."""
        w, h = window_size
        self.io.display_size = imgui.ImVec2(max(w, 0), max(h, 0))
        if w > 0 and h > 0:
            self.io.display_framebuffer_scale = imgui.ImVec2(buffer_size[0] / w,
                                                             buffer_size[1] / h)

    def mouse_position(self, x: float, y: float) -> None:
        """The cursor moved to (x, y), window units from the top left."""
        self.io.add_mouse_pos_event(float(x), float(y))

    def mouse_button(self, x: float, y: float, button: int, down: bool) -> None:
        """A mouse button went down or up at (x, y)."""
        index = self._buttons.get(button)
        if index is None:
            return
        self.mouse_position(x, y)
        self.io.add_mouse_button_event(index, down)

    def scroll(self, dx: float, dy: float) -> None:
        """The wheel turned (dy > 0: away from the user)."""
        self.io.add_mouse_wheel_event(float(dx), float(dy))

    def key(self, code: Any, action: Any, modifiers: Any) -> None:
        """A key went down, repeated or went up; `modifiers` has shift, ctrl and alt."""
        io = self.io
        io.add_key_event(imgui.Key.mod_shift, bool(getattr(modifiers, "shift", False)))
        io.add_key_event(imgui.Key.mod_ctrl, bool(getattr(modifiers, "ctrl", False)))
        io.add_key_event(imgui.Key.mod_alt, bool(getattr(modifiers, "alt", False)))
        key = self._key_map.get(code)
        if key is not None:
            io.add_key_event(key, action != self.keys.ACTION_RELEASE)

    def text(self, char: str) -> None:
        """A character was typed."""
        self.io.add_input_characters_utf8(char)

    @property
    def wants_mouse(self) -> bool:
        """Whether ImGui uses the mouse now (the camera should then ignore it)."""
        return bool(self.io.want_capture_mouse)

    @property
    def wants_keyboard(self) -> bool:
        """Whether ImGui uses the keyboard now (hotkeys should then be ignored)."""
        return bool(self.io.want_capture_keyboard)
