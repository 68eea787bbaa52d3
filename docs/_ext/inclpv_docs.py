"""Pages of the documentation that are generated at build time, never typed:

* the reference of ``config/config.yaml`` and of a system file, from the JSON schemas
  shipped with the package (every key, its type, its default or whether it is required,
  and its meaning);
* the command line, from ``python -m inclpv STAGE --help``;
* the results, from what a pipeline run left under ``results/`` (the replication summary,
  the tables, the figures), or a note that none has run yet;
* the package's layers, from import-linter's layers contract in ``pyproject.toml``, and
  every module of ``src/inclpv/`` with the first line of its docstring.

They are written under ``docs/_generated/`` (git-ignored) when the build starts.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "docs" / "_generated"
SCHEMAS = ROOT / "src" / "inclpv" / "schemas"


# --------------------------------------------------------------------------- schema reference


def _type(node: dict, defs: dict) -> str:
    if "$ref" in node:
        name = node["$ref"].rsplit("/", 1)[-1]
        return {
            "expression": "number or expression",
            "identifier": "name",
            "interval": "[min, max]",
            "channels": "value or list (one per channel)",
            "embedding": "mapping",
            "scenario": "mapping",
            "signal": "mapping",
            "range": "mapping (start, stop, count)",
            "reference_step": "[time, level]",
        }.get(name, name)
    if "enum" in node:
        return "one of " + ", ".join(f"``{v}``" for v in node["enum"])
    if "const" in node:
        return f"``{node['const']}``"
    if "oneOf" in node:
        return " or ".join(_type(option, defs) for option in node["oneOf"])
    kind = node.get("type", "any")
    kinds = kind if isinstance(kind, list) else [kind]
    words = {
        "object": "mapping",
        "array": "list",
        "number": "number",
        "integer": "integer",
        "string": "text",
        "boolean": "true/false",
        "null": "null",
    }
    return " or ".join(words.get(k, k) for k in kinds)


def _bounds(node: dict) -> str:
    parts = []
    for key, symbol in (("minimum", "≥"), ("exclusiveMinimum", ">"), ("maximum", "≤"), ("exclusiveMaximum", "<")):
        if key in node:
            parts.append(f"{symbol} {node[key]}")
    return ", ".join(parts)


def _rows(node: dict, defs: dict, path: list[str], defaults, required: set[str]):
    for key, child in (node.get("properties") or {}).items():
        name = ".".join(path + [key])
        ref = child.get("$ref") or next((o["$ref"] for o in child.get("oneOf", []) if "$ref" in o), None)
        target = defs.get(ref.rsplit("/", 1)[-1], {}) if ref else child  # a oneOf's mapping has rows of its own
        description = " ".join(str(child.get("description") or target.get("description", "")).split())
        if defaults is not None:
            value = _lookup(defaults, path + [key])
            section = isinstance(value, dict) and "properties" in target  # its keys have rows of their own
            flow = yaml.safe_dump(value, default_flow_style=True, width=10**6).strip().removesuffix("...").strip()
            shown = "" if section or value is None else f"``{flow}``"
        else:
            shown = "required" if key in required else "optional"
        bounds = _bounds(child)
        yield name, _type(child, defs) + (f" ({bounds})" if bounds else ""), shown, description
        if target.get("type") == "object" or "properties" in target:
            yield from _rows(target, defs, path + [key], defaults, set(target.get("required", [])))
        items = target.get("items")
        if isinstance(items, dict) and "properties" in items:
            yield from _rows(items, defs, path + [key, "*"], defaults, set(items.get("required", [])))


def _lookup(data, path):
    for key in path:
        if not isinstance(data, dict) or key not in data:
            return None
        data = data[key]
    return data


def _table(rows, header) -> str:
    def cell(text):
        return str(text).replace("|", "\\|")

    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(c) for c in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def schema_reference(schema_file: str, defaults_file: Path | None) -> str:
    schema = yaml.safe_load((SCHEMAS / schema_file).read_text())
    defs = schema.get("$defs", {})
    defaults = yaml.safe_load(defaults_file.read_text()) if defaults_file else None
    rows = [
        (f"``{name}``", kind, shown, description)
        for name, kind, shown, description in _rows(schema, defs, [], defaults, set(schema.get("required", [])))
    ]
    header = ("key", "type", "shipped value" if defaults is not None else "needed", "meaning")
    text = _table(rows, header)
    nested = [(name, d) for name, d in defs.items() if name in ("embedding", "scenario", "signal")]
    for name, node in nested:
        text += f"\n## `{name}` entries\n\n{' '.join(str(node.get('description', '')).split())}\n\n"
        text += _table(
            [(f"``{n}``", k, s, d) for n, k, s, d in _rows(node, defs, [], None, set(node.get("required", [])))],
            ("key", "type", "needed", "meaning"),
        )
    return text


# --------------------------------------------------------------------------- command line


def command_line() -> str:
    def helptext(*args):
        run = subprocess.run(
            [sys.executable, "-m", "inclpv", *args, "--help"],
            capture_output=True,
            text=True,
            cwd=ROOT,
            env={"PYTHONPATH": str(ROOT / "src"), "PATH": "", "COLUMNS": "100"},
        )
        return run.stdout

    top = helptext()
    stages = top.split("{", 1)[1].split("}", 1)[0].split(",")
    text = "```text\n$ python -m inclpv --help\n" + top + "```\n"
    for stage in stages:
        text += f"\n## `{stage}`\n\n```text\n" + helptext(stage) + "```\n"
    return text


# --------------------------------------------------------------------------- results

FIGURES = [
    ("duffing_undisturbed", "Fig. 5: Duffing, no disturbance"),
    ("duffing_disturbed", "Fig. 6: Duffing, input disturbance"),
    ("disk_undisturbed", "Fig. 8: unbalanced disk, no disturbance (simulated)"),
    ("disk_disturbed", "Fig. 9: unbalanced disk, 50 V input disturbance (simulated)"),
    ("scorletti", "Fig. 10: the example of Scorletti et al."),
    *[
        (f"{system}_{what}", f"{title}: {caption}")
        for system, title in (("duffing", "Duffing"), ("disk", "Unbalanced disk"), ("scorletti", "Scorletti et al."))
        for what, caption in (
            ("scheduling", "the scheduling signals of both controllers against P"),
            ("frozen_gain", "the frozen closed-loop H-infinity norm over P under gamma"),
            ("velocity", "the velocity-form controller against the other two"),
        )
    ],
    ("incremental_gain", "The measured incremental gain of every closed loop against its gamma"),
    ("sweep", "The disturbance sweep"),
    ("sampling_study", "The sampling-time study: the frozen discrete gain against the sampling time"),
    ("sampled_design", "The continuous and the sampled design at the sampling time: overshoot and sampled-data gain"),
    ("design_comparison", "The designs compared across sampling times: the sampled-data gain of each"),
]
TABLES = [
    ("gamma", "The gains"),
    ("metrics", "The runs' metrics"),
    ("embedding", "The embeddings"),
    ("scheduling", "The scheduling ranges attained"),
    ("table1_disk_parameters", "Table I: the disk's parameters"),
    ("examples_gamma", "The examples' gains"),
    ("incremental_gain", "The measured incremental gain"),
    ("sweep_summary", "The disturbance sweep"),
    ("velocity_metrics", "The velocity form's metrics"),
    ("derived_scheduling", "Scheduling maps derived from the dynamics against the hand-written ones"),
    ("scheduling_reduction", "Fewer scheduling variables: gamma against the number kept"),
    ("sampled_metrics", "The experiment twin: the sampled-data runs' metrics"),
    ("sampling_study_summary", "The sampling-time study: the largest Ts at which every claim holds"),
    ("pole_regions", "Designs that fit the sampling time: gamma without and with a pole region"),
    ("sampled_design", "The continuous and the sampled design in the experiment twin"),
    (
        "design_comparison_summary",
        "The designs compared across sampling times: continuous (each discretization), pole region, discrete-time",
    ),
]


def results_page(results: Path) -> str:
    if not (results / "replication.md").is_file():
        return (
            "```{note}\nNo pipeline run has left its results under `results/` yet. Run `make replicate` "
            "(or `snakemake --cores 2`) and build the docs again: this page then shows the replication "
            "summary, the tables and the figures of that run.\n```\n"
        )
    media = OUT / "figures"  # the summary's images are figures/NAME.png, relative to results/
    if media.exists():
        shutil.rmtree(media)
    media.mkdir(parents=True)
    for png in sorted((results / "figures").rglob("*.png")):
        target = media / png.relative_to(results / "figures")
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(png, target)
    summary = (results / "replication.md").read_text().splitlines()
    if summary and summary[0].startswith("# "):  # its title: this section's heading
        summary = summary[1:]
    summary = "\n".join(("#" + line if line.startswith("#") else line) for line in summary)
    text = "## The replication summary\n\n" + summary + "\n"
    more = ""
    for name, caption in FIGURES:
        shown = f"figures/{name}.png" in summary  # the summary shows the replication's figures itself
        if (media / f"{name}.png").is_file() and not shown:  # a directive's path is relative to the including page
            more += f"\n```{{figure}} _generated/figures/{name}.png\n:width: 90%\n\n{caption}\n```\n"
    if more:
        text += "\n## Figures of the targets beyond the replication\n" + more
    text += "\n## Tables\n"
    for name, title in TABLES:
        table = results / "tables" / f"{name}.md"
        if table.is_file():
            text += f"\n### {title}\n\nFrom `results/tables/{name}.csv`.\n\n" + table.read_text() + "\n"
    return text


# --------------------------------------------------------------------------- the layers


def _summary(path: Path) -> str:
    """The summary (first paragraph) of a module's docstring (or of a package's ``__init__.py``)."""
    import ast

    doc = ast.get_docstring(ast.parse(path.read_text())) or ""
    summary = " ".join(doc.split("\n\n")[0].split()).replace("|", "\\|")
    return re.sub(r":(\w+):`", r"{\1}`", summary)  # reST roles in MyST


def layers_page() -> str:
    """The layers contract as a diagram (top imports bottom, never the reverse) and a table
    of every module, grouped by layer."""
    import tomllib

    contracts = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]["contracts"]
    (layers,) = [contract["layers"] for contract in contracts if contract["type"] == "layers"]
    package = ROOT / "src" / "inclpv"
    lines = [", ".join(f"inclpv.{name.strip()}" for name in layer.split("|")) for layer in layers]
    diagram = ["```text", "\n    ↓ imports\n".join(lines), "```"]
    rows = ["| layer | module | what it holds |", "|---|---|---|"]
    for layer in layers:
        for name in (part.strip() for part in layer.split("|")):
            target = package / name
            if target.is_dir():
                rows.append(f"| `inclpv.{name}` | | {_summary(target / '__init__.py')} |")
                modules = sorted(p for p in target.glob("*.py") if p.name != "__init__.py")
                modules += sorted(p / "__init__.py" for p in target.iterdir() if (p / "__init__.py").is_file())
                for module in modules:
                    stem = module.parent.name if module.name == "__init__.py" else module.stem
                    rows.append(f"| | `{stem}` | {_summary(module)} |")
            else:
                rows.append(f"| `inclpv.{name}` | | {_summary(target.with_suffix('.py'))} |")
    return "\n".join(diagram) + "\n\n" + "\n".join(rows) + "\n"


def generate(app=None) -> None:
    if app is not None and not app.config.inclpv_generated_pages:
        return
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "config-keys.md").write_text(schema_reference("config.schema.yaml", ROOT / "config" / "config.yaml"))
    (OUT / "system-keys.md").write_text(schema_reference("system.schema.yaml", None))
    (OUT / "command-line.md").write_text(command_line())
    (OUT / "results.md").write_text(results_page(ROOT / "results"))
    (OUT / "layers.md").write_text(layers_page())


def setup(app):
    # False: a build of other sources (a test's sample project) that includes none of the pages
    app.add_config_value("inclpv_generated_pages", True, "env")
    app.connect("builder-inited", generate)
    return {"parallel_read_safe": True}
