"""Measurement configuration files (TOML): reading and validation against the schema.

The schema (every key, its type, default, range and the rules across keys) is
:mod:`panodic.io.config_schema`; the commented templates are :mod:`panodic.io.config_templates`.
Every key has its unit in its name where a unit applies. Unknown keys, wrong types, values out of
range and missing files are :class:`ConfigError` whose message names the key
(``dic.zncc_min``) or the file, raised before any work.
"""

from __future__ import annotations

import glob
import pathlib
import tomllib
from dataclasses import dataclass

from pydantic import ValidationError

from panodic.errors import ConfigError
from panodic.io import config_schema
from panodic.io.config_schema import SECTIONS, rig_model, sections_of

FORMATS = config_schema.FORMATS


@dataclass(frozen=True)
class Config:
    """A validated configuration: ``sections[section][key]`` (plain values, defaults filled),
    the typed model ``settings`` (:class:`~panodic.io.config_schema.RunConfig`) and the file it
    came from."""

    sections: dict
    path: pathlib.Path | None
    text: str
    settings: config_schema.RunConfig | None = None

    def __getitem__(self, section: str) -> dict:
        return self.sections[section]

    def resolve(self, relative: str) -> pathlib.Path:
        """A path from the file, relative to the configuration file's folder."""
        p = pathlib.Path(relative).expanduser()
        base = self.path.parent if self.path else pathlib.Path.cwd()
        return p if p.is_absolute() else base / p

    def image_path(self, camera: str, state: str) -> pathlib.Path:
        pattern = self.sections["images"]["pattern"]
        found = sorted(glob.glob(str(self.resolve(pattern.format(camera=camera, state=state)))))
        if len(found) != 1:
            what = "no file matches" if not found else f"{len(found)} files match"
            raise ConfigError(
                f"images.pattern: {what} '{pattern.format(camera=camera, state=state)}' for camera "
                f"'{camera}', state '{state}'; each camera and state needs exactly one image"
            )
        return pathlib.Path(found[0])


_TYPE_NAMES = {"int": "an integer", "float": "a number", "bool": "true or false",
               "string": "a string", "str": "a string", "list": "a list", "literal": "one of"}


def _limit_words(key: str, err_type: str, limit) -> str:
    """"must be > 0" in the words of the key's unit (a positive length in mm, ...)."""
    if err_type == "gt" and limit == 0:
        if key.endswith("_mm"):
            return "must be a positive length in mm"
        if key.endswith("_px"):
            return "must be a positive number of pixels"
        return "must be > 0"
    return {"ge": f"must be >= {limit}", "gt": f"must be > {limit}",
            "le": f"must be <= {limit}", "lt": f"must be < {limit}"}[err_type]


def _sub_model(model, name: str):
    """The model of field ``name`` of ``model`` (a table, or the tables of a ``dict``), or None."""
    import typing

    f = model.model_fields.get(name) if model is not None else None
    if f is None:
        return None
    ann = f.annotation
    for cand in (ann, *typing.get_args(ann)):
        if isinstance(cand, type) and hasattr(cand, "model_fields"):
            return cand
    return None


def _model_at(path: list[str], sections: dict):
    """The pydantic model of the table at ``path`` (``["rig", "bath"]``), or None."""
    if not path or path[0] not in sections:
        return None
    model = sections[path[0]]
    for i, name in enumerate(path[1:], start=1):
        if path[i - 1] == "cameras" and model is not None and "position_mm" in model.model_fields:
            continue  # [rig.cameras.NAME]: the camera's own table
        model = _sub_model(model, name)
        if model is None:
            return None
    return model


def _message(err: dict, sections: dict = SECTIONS) -> str:
    """One pydantic error in the configuration's words: the key, the rule, the value
    (``sections``: the models of the configuration's rig type, :func:`sections_of`)."""
    loc = list(err["loc"])
    path = []
    for part in loc:  # the dotted key: the names before the first list index
        if isinstance(part, int):
            break
        path.append(str(part))
    indexed = len(path) < len(loc)
    section = path[0] if path else ""
    key = ".".join(path)
    err_type, ctx, value = err["type"], err.get("ctx") or {}, err.get("input")
    got = f"; got {value!r}"
    if err_type == "missing":
        return f"missing required key {key}"
    if err_type == "extra_forbidden":
        if len(path) == 1:
            return f"unknown section [{section}]; known sections: {', '.join(sections)}"
        model = _model_at(path[:-1], sections)
        known = ", ".join(model.model_fields) if model is not None else "(see the template)"
        return f"unknown key {key}; known keys in [{'.'.join(path[:-1])}]: {known}"
    if err_type in ("model_type", "model_attributes_type", "dict_type"):
        return f"[{key}] must be a table of keys"
    if err_type == "literal_error":
        choices = ", ".join(str(c).strip("'") for c in ctx.get("expected", "").split(" or "))
        choices = choices.replace("', '", ", ")
        return f"{key} must be one of {choices}{got}"
    if err_type in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        short = {"greater_than": "gt", "greater_than_equal": "ge", "less_than": "lt",
                 "less_than_equal": "le"}[err_type]
        rule = _limit_words(key, short, ctx.get(short))
        model = _model_at(path[:-1], sections) if len(path) >= 2 else None
        field = model.model_fields.get(path[-1]) if model is not None else None
        if field is not None and field.description and err_type != "greater_than":
            rule += f" ({field.description})"
        return f"{key} {rule}{got}"
    if err_type in ("too_short", "too_long"):
        return f"{key} must list at least one name{got}"
    base = err_type.split("_")[0]
    if err_type.endswith("_type") or err_type.endswith("_parsing") or base in _TYPE_NAMES and \
            err_type != "value_error":
        what = _TYPE_NAMES.get(base, base)
        if indexed:
            return f"{key} must be a list of {what.split(' ', 1)[-1]}s{got}"
        return f"{key} must be {what}{got} ({type(value).__name__})"
    msg = err["msg"].removeprefix("Value error, ")
    if len(path) >= 2:  # a field rule: its words, after the key
        return f"{key} {msg}{got}"
    return msg  # a rule across keys names its keys itself


def validate(data: dict, path: pathlib.Path | None = None, text: str = "") -> Config:
    """Check a parsed TOML mapping against the schema (:mod:`panodic.io.config_schema`), fill
    defaults, return a Config; the first problem is a :class:`ConfigError` naming its key."""
    if not isinstance(data, dict):
        raise ConfigError("a configuration is a TOML document of [sections]")
    rig = data.get("rig")
    kind = rig.get("type") if isinstance(rig, dict) else None
    kind = kind if isinstance(kind, str) else None  # a wrong type is named by the schema
    sections = sections_of(kind)  # the rig's own keys merged into their sections
    filled = {name: data.get(name, {}) for name in sections} | {
        k: v for k, v in data.items() if k not in sections}
    try:
        model = rig_model(kind).model_validate(filled)
    except ValidationError as exc:
        errors = exc.errors(include_url=False)
        more = f" (and {len(errors) - 1} more problem(s))" if len(errors) > 1 else ""
        raise ConfigError(_message(errors[0], sections) + more) from None
    return Config(model.model_dump(), path, text, model)


def load_rig(cfg: Config):
    """The rig geometry (:mod:`panodic.rigs`) the configuration's ``[rig]`` tables describe, its
    cameras in the order of ``images.cameras``; errors name the key."""
    from panodic.errors import PanodicError

    desc = cfg.settings.rig if cfg.settings is not None else None
    if desc is None:
        from panodic.rigs import rig_type

        desc = rig_type(cfg["rig"]["type"]).description.model_validate(cfg["rig"])
    try:
        return desc.rig(cfg["images"]["cameras"])
    except (ValueError, PanodicError) as exc:
        raise ConfigError(f"[rig]: {exc}") from None


def load_config(path, *, check_calibration_file: bool = True) -> Config:
    """Read and validate a TOML configuration file; errors name the file and the key.

    ``check_calibration_file=False`` skips the check that ``calibration.file`` exists and reads
    (for ``panodic calibrate rig``, which writes it).
    """
    p = pathlib.Path(path)
    if not p.is_file():
        raise ConfigError(f"configuration file not found: {p}")
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{p}: not a text file (byte {exc.start} is not UTF-8); write the "
                          "configuration as UTF-8 TOML (`panodic config --template RIG`)") from None
    except OSError as exc:
        raise ConfigError(f"{p}: cannot be read ({exc.strerror})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: not valid TOML ({exc})") from None
    try:
        cfg = validate(data, p.resolve(), text)
    except ConfigError as exc:
        raise ConfigError(f"{p}: {exc}") from None
    cal = cfg["calibration"]["file"]
    if cal and check_calibration_file:
        cal_path = cfg.resolve(cal)
        if not cal_path.is_file():
            raise ConfigError(f"{p}: calibration.file not found: {cal_path}")
        try:
            import json

            json.loads(cal_path.read_text())
        except (UnicodeDecodeError, ValueError):
            raise ConfigError(
                f"{p}: calibration.file {cal_path} is not a readable calibration "
                "file (JSON expected; write one with `panodic calibrate`)"
            ) from None
    return cfg
