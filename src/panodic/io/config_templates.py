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


def _rounded(value):
    """An example value as a person types it (lengths to 1 nm: no 1e-16 residues)."""
    if isinstance(value, float):
        return round(value, 9) + 0.0
    if isinstance(value, list):
        return [_rounded(v) for v in value]
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    return value


def _table_lines(model, values: dict, prefix: str, notes: dict, examples: dict,
                 comments: bool = True) -> list[str]:
    """``key = value  # description`` lines of one table of ``model`` (its plain keys; keys
    whose value is None are left out), then its sub-tables ``[prefix.name]`` (a table field, or
    one table per entry of a dict of tables: only the first one commented)."""
    lines, subs = [], []
    for key, f in model.model_fields.items():
        full = f"{prefix}.{key}"
        value = examples.get(full, values.get(key))
        sub = _sub_table(model, key)
        if sub is not None:
            subs.append((key, sub, value, f.description or ""))
            continue
        if value is None:
            continue
        lines += _line(key, value, notes.get(full, f.description or "") if comments else "")
    for key, sub, value, comment in subs:
        if isinstance(value, dict) and key in _DICT_TABLES:
            for i, (name, entry) in enumerate(value.items()):
                head = f"[{prefix}.{key}.{name}]"
                lines += ["", head + (f"  # {comment}" if comment and not i else "")]
                lines += _table_lines(sub, entry, f"{prefix}.{key}.{name}", notes, examples,
                                      comments and not i)
            continue
        lines += ["", f"[{prefix}.{key}]" + (f"  # {comment}" if comment else "")]
        lines += _table_lines(sub, value or {}, f"{prefix}.{key}", notes, examples)
    return lines


#: Fields that hold one table per entry (``[rig.cameras.NAME]``).
_DICT_TABLES = ("cameras",)


def _sub_table(model, key: str):
    """The model of a table-valued field (or of each entry of a dict of tables), else None."""
    import typing

    ann = model.model_fields[key].annotation
    for cand in (ann, *typing.get_args(ann)):
        if isinstance(cand, type) and hasattr(cand, "model_fields"):
            return cand
    return None


def template(rig: str, description=None) -> str:
    """A fully commented example configuration for ``rig``: every key of the schema the rig
    uses (its own keys too, :func:`panodic.io.config_schema.sections_of`), with the rig's
    example values and each key's description as its comment.

    ``description``: the [rig] tables to write (a rig description of that type, e.g. a
    ``panodic synth`` data set's rig); default: the rig type's paper rig with cameras cam1..camN.
    """
    from panodic.rigs import rig_names, rig_type

    spec = rig_type(rig)
    if description is None:
        geometry = spec.geometry()
        names = [f"cam{k + 1}" for k in range(geometry.n_cameras)]
        rig_values = _rounded(spec.describe(geometry, names).model_dump())
        cameras = names
    else:
        rig_values = description.model_dump()
        cameras = list(description.cameras)
    rig_values["type"] = rig
    values = {**_EXAMPLES, "rig.type": rig, "images.cameras": cameras, **spec.template_values}
    notes = {"rig.type": " | ".join(rig_names()), **spec.template_notes}
    lines = [f"# panodic measurement configuration ({rig} rig). Units are in the key names.", ""]
    for section, model in sections_of(rig).items():
        if section == "rig":
            frame = (model.__doc__ or "").split("World frame", 1)
            lines.append("[rig]  # the rig as you know it (nominal: the calibration measures the "
                         "real poses)")
            if len(frame) == 2:
                words = " ".join(("World frame" + frame[1]).replace("``", "").split())
                lines += ["# " + w for w in textwrap.wrap(words, width=_WIDTH - 2)]
            lines += _table_lines(model, rig_values, "rig", notes, values)
            lines.append("")
            continue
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
    head = re.search(rf"^\[{re.escape(section)}\][ \t]*(#.*)?$", text, flags=re.M)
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
