"""Commented configuration templates (``panodic config --template RIG``), written from the
schema (:mod:`panodic.io.config_schema`: every key with its description as the comment) and the
rig's registry entry (its [calibration] keys and example values); :func:`set_key` edits one
value of such a text (``panodic synth`` writes its data sets' configurations with it).
"""

from __future__ import annotations

import json
import re
import textwrap

from panodic.errors import ConfigError
from panodic.io.config_schema import sections_of

__all__ = ["template", "set_key", "toml_value"]

#: Values a template shows where the schema's default is not the example (section.key -> value).
_EXAMPLES = {
    "rig.description_file": "rig.json",
    "images.pattern": "images/{camera}/{state}.tif",
    "images.cameras": ["cam1", "cam2", "cam3", "cam4"],
    "images.states": ["state000", "state001"],
    "images.reference_state": "state000",
    "images.reference_camera": "cam1",
}
_COMMENT_COLUMN = 34
_WIDTH = 100


def toml_value(value) -> str:
    """``value`` as TOML text (strings quoted, booleans lower case, lists of values)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return repr(value)


def _line(key: str, value, comment: str) -> list[str]:
    """``key = value  # comment``, the comment wrapped onto ``#   `` lines."""
    head = f"{key} = {toml_value(value)}"
    if not comment:
        return [head]
    pad = max(_COMMENT_COLUMN, len(head) + 1)
    first = _WIDTH - pad - 2
    words = textwrap.wrap(comment, width=max(20, first))
    if not words:
        return [head]
    out = [f"{head.ljust(pad)}# {words[0]}"]
    rest = " ".join(words[1:])
    out += ["#   " + w for w in textwrap.wrap(rest, width=_WIDTH - 4)] if rest else []
    return out


def template(rig: str) -> str:
    """A fully commented example configuration for ``rig``: every key of the schema the rig
    uses (its own keys too, :func:`panodic.io.config_schema.sections_of`), with the rig's
    example values and each key's description as its comment."""
    from panodic.rigs import rig_names, rig_type

    spec = rig_type(rig)
    values = {**_EXAMPLES, "rig.type": rig, **spec.template_values}
    notes = {"rig.type": " | ".join(rig_names()), **spec.template_notes}
    lines = [f"# panodic measurement configuration ({rig} rig). Units are in the key names.", ""]
    for section, model in sections_of(rig).items():
        keys = (spec.template_calibration_keys if section == "calibration"
                else tuple(model.model_fields))
        lines.append(f"[{section}]")
        for key in keys:
            f = model.model_fields[key]
            full = f"{section}.{key}"
            value = values[full] if full in values else f.default
            lines += _line(key, value, notes.get(full, f.description or ""))
        lines.append("")
    return "\n".join(lines)


def set_key(text: str, key: str, value: str) -> str:
    """Set ``key = value`` (``value`` as TOML text) in a configuration text, keeping the comment.

    ``key`` is ``"section.key"`` or a key name that only one section of the schema has;
    ConfigError when the text has no such line."""
    section, _, name = key.rpartition(".")
    if not section:
        rig = re.search(r'^type = "([^"]*)"', text, flags=re.M)
        models = sections_of(rig.group(1) if rig else None)
        owners = [sec for sec, model in models.items() if name in model.model_fields]
        if len(owners) != 1:
            raise ConfigError(f"set_key: {key!r} is in sections {owners}; write 'section.{key}'")
        section = owners[0]
    head = re.search(rf"^\[{re.escape(section)}\]\s*$", text, flags=re.M)
    if head is None:
        raise ConfigError(f"the configuration text has no [{section}] section")
    start = head.end()
    nxt = re.search(r"^\[", text[start:], flags=re.M)
    end = start + nxt.start() if nxt else len(text)
    pattern = rf"^{re.escape(name)} = (\[[^\]]*\]|\"[^\"]*\"|[^\s#]+)"
    body, n = re.subn(pattern, lambda _m: f"{name} = {value}", text[start:end], count=1,
                      flags=re.M)
    if n != 1:
        raise ConfigError(f"the configuration template has no {section}.{name} line")
    return text[:start] + body + text[end:]
