"""Reading scenario files: TOML → a validated :class:`~.schema.Scenario`.

:func:`load_scenario` reports every problem of a file at once, each with its dotted path, as a
:class:`~asv_jsbsim.errors.ScenarioError`. Shipped scenarios are found by name
(:func:`find_scenario`); the JSON Schema for editors is :func:`json_schema` (shipped as
``scenarios/scenario.schema.json``).
"""

from __future__ import annotations

import hashlib
import json
import re
import tomllib
from pathlib import Path

from pydantic import ValidationError

from ..errors import ScenarioError
from ..resources import scenario_dir
from .checks import scenario_problems
from .schema import SCHEMA_ID, Scenario

__all__ = ["MAX_FILE_BYTES", "MAX_NESTING", "find_scenario", "format_validation_error",
           "json_schema", "load_scenario", "parse_scenario", "scenario_purpose",
           "scenario_sha256", "shipped_scenarios"]

#: A scenario file is a few kB; anything past this is not one.
MAX_FILE_BYTES = 1_000_000
#: Deepest nesting of arrays/tables (and longest dotted key) accepted before parsing.
MAX_NESTING = 12
_STRINGS = re.compile(r'"""[\s\S]*?"""|\'\'\'[\s\S]*?\'\'\'|"(?:\\.|[^"\\\n])*"|\'[^\'\n]*\'')


def find_scenario(name_or_path: str | Path) -> Path:
    """A scenario file by path, or a shipped one by name (``case1_nominal`` or
    ``case1_nominal.toml`` when no such file is in the current folder)."""
    p = Path(name_or_path)
    if p.exists() or p.parent != Path(".") or p.suffix not in ("", ".toml"):
        return p
    shipped = scenario_dir() / f"{p.stem}.toml"
    return shipped if shipped.exists() else p


def shipped_scenarios() -> list[Path]:
    return sorted(scenario_dir().glob("*.toml"))


#: The kinds of the tables chosen by a ``kind`` key, for the message when it is missing.
_KINDS = {"command": ("step", "doublet", "ramp", "sine", "piecewise")}


def format_validation_error(err: ValidationError) -> list[str]:
    out = []
    for e in err.errors():
        loc = ".".join(str(p) for p in e["loc"] if p not in _KINDS["command"]) or "(top level)"
        msg = e["msg"].removeprefix("Value error, ")
        if e["type"] == "union_tag_not_found":  # pydantic: "Unable to extract tag using ..."
            tags = (e.get("ctx") or {}).get("discriminator", "'kind'").strip("'")
            msg = f"{tags} is missing: say which kind this table is"
            kinds = _KINDS.get(loc.split(".")[-1])
            if kinds:
                msg += f" ({', '.join(kinds)})"
        out.append(f"{loc}: {msg}" + (f" (got {e['input']!r})" if e["type"] in (
            "extra_forbidden", "literal_error") else ""))
    return out


def parse_scenario(data: dict, source: str = "<scenario>") -> Scenario:
    """Validate a scenario document: its fields (:mod:`.schema`), then the checks across fields
    and against the aircraft (:mod:`.checks`); raises :class:`ScenarioError` listing every
    problem with its path."""
    if not isinstance(data, dict):
        raise ScenarioError(source, ["(top level): a scenario is a table of keys"])
    try:
        sc = Scenario.model_validate(data)
    except ValidationError as err:
        raise ScenarioError(source, format_validation_error(err)) from None
    except RecursionError:
        raise ScenarioError(source, ["(top level): nested too deeply"]) from None
    problems = scenario_problems(sc)
    if problems:
        raise ScenarioError(source, problems)
    return sc


def _nesting_problem(text: str) -> str | None:
    """Too deep a nesting of arrays/inline tables, or too long a dotted key (checked before
    parsing: the TOML parser recurses on them)."""
    bare = _STRINGS.sub('""', text)
    depth = worst = 0
    for ch in bare:
        if ch in "[{":
            depth += 1
            worst = max(worst, depth)
        elif ch in "]}":
            depth = max(depth - 1, 0)
    if worst > MAX_NESTING + 1:  # a [[table]] header counts two
        return f"arrays or tables nested {worst} deep (at most {MAX_NESTING})"
    for line in bare.splitlines():
        key = line.split("=", 1)[0] if "=" in line else line.strip().strip("[]")
        if key.count(".") >= MAX_NESTING:
            return f"a dotted key {key.count('.') + 1} levels deep (at most {MAX_NESTING})"
    return None


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario: a TOML file, or a shipped scenario by name
    (:func:`find_scenario`). Errors name the file and every problem."""
    p = find_scenario(path)
    try:
        if p.is_dir():
            raise ScenarioError(str(p), ["cannot read the file: it is a folder"])
        with open(p, "rb") as fh:  # at most the limit + 1 bytes: /dev/zero, a pipe too
            raw = fh.read(MAX_FILE_BYTES + 1)
        if len(raw) > MAX_FILE_BYTES:
            raise ScenarioError(str(p), [f"the file is larger than {MAX_FILE_BYTES} bytes; "
                                         "a scenario is a short TOML file"])
        text = raw.decode("utf-8")
    except FileNotFoundError:
        raise ScenarioError(str(p), ["no such file, and no shipped scenario of that name "
                                     "(`asv-jsbsim scenarios` lists them)"]) from None
    except UnicodeDecodeError:
        raise ScenarioError(str(p), ["cannot read the file: it is not UTF-8 text (a scenario "
                                     "is a TOML file)"]) from None
    except OSError as err:
        raise ScenarioError(str(p), [f"cannot read the file: {err.strerror or err}"]) from None
    nested = _nesting_problem(text)
    if nested:
        raise ScenarioError(str(p), [f"(top level): {nested}"])
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(str(p), [f"not valid TOML: {err}"]) from None
    except RecursionError:
        raise ScenarioError(str(p), ["(top level): nested too deeply"]) from None
    return parse_scenario(data, str(p))


def scenario_purpose(path: Path) -> str:
    """The one-line purpose: the first comment line of the file (or its description)."""
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("#:"):  # an editor directive (#:schema ...)
            continue
        if line.startswith("#"):
            return line.lstrip("# ").strip()
        if line.strip():
            break
    return ""


def scenario_sha256(sc: Scenario, *, without: dict[str, tuple[str, ...]] | None = None) -> str:
    """SHA-256 of the scenario's content (its validated fields, not the file's text);
    ``without`` drops fields, e.g. ``{"monte_carlo": ("runs", "seed")}``."""
    d = sc.model_dump(mode="json")
    for section, keys in (without or {}).items():
        d[section] = {k: v for k, v in d[section].items() if k not in keys}
    return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()


def json_schema() -> str:
    """JSON Schema of a scenario file, for editors (TOML language servers use it too)."""
    schema = Scenario.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["$id"] = SCHEMA_ID
    schema["title"] = "asv-jsbsim scenario"
    return json.dumps(schema, indent=2, sort_keys=True) + "\n"
