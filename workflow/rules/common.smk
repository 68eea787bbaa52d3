# Shared helpers: the systems found in config/systems (each validated by inclpv.workflow.config),
# the interpreter, and the source files each stage depends on (so a code change reruns
# exactly the stages that use it).
import sys
from pathlib import Path

from snakemake.exceptions import WorkflowError

from inclpv.workflow.code_dependencies import cached_stage_sources
from inclpv.names import CONTROLLER_KINDS, VELOCITY, designed_kind
from inclpv.workflow.config import KINDS, ConfigError, check_gain_systems, check_sweep, global_config_from_dict
from inclpv.workflow.workflow_systems import workflow_systems
from inclpv.workflow.snakemake_workarounds import apply_workarounds

PY = sys.executable
# On the tested Snakemake versions: a SIGTERM (kill, a time limit) stops the run instead of
# deadlocking it, and a finished run exits at once, not up to 1 s after its last job.
apply_workarounds()

try:  # schema + semantic validation; one readable message, no traceback
    SETTINGS = global_config_from_dict(config, "config/config.yaml")
    # each system's name, file and scenarios (inclpv.workflow.workflow_systems.SystemEntry): every file validated by
    # load_systems, once for its contents (sympy is not loaded when none changed)
    SPECS = workflow_systems(config["systems_dir"], ".snakemake/inclpv")  # the paper's systems: the default target
    EXAMPLE_SPECS = workflow_systems(config["examples_dir"], ".snakemake/inclpv") if config.get("examples_dir") else {}
    clash = sorted(set(SPECS) & set(EXAMPLE_SPECS))
    if clash:
        raise ConfigError(
            f"{config['examples_dir']}: example systems {clash} have the names of systems in "
            f"{config['systems_dir']}"
        )
    SYSTEMS = sorted(SPECS)
    EXAMPLES = sorted(EXAMPLE_SPECS)
    ALL_SPECS = {**SPECS, **EXAMPLE_SPECS}
    check_sweep(SETTINGS.sweep, ALL_SPECS)
    check_gain_systems(SETTINGS.incremental_gain, ALL_SPECS)
except ConfigError as err:
    sys.exit(f"inclpv: configuration error: {err}")

# Stages read their settings from a file (python -m inclpv --config FILE); where Snakemake's
# config differs from config/config.yaml (--configfile overlays, --config KEY=VALUE), the
# merged config is written once and handed to every job through INCLPV_CONFIG.
import hashlib
import os

import yaml

if config != yaml.safe_load(Path("config/config.yaml").read_text()):
    _merged = yaml.safe_dump(config, sort_keys=True)
    _path = Path(".snakemake/inclpv") / f"config-{hashlib.sha256(_merged.encode()).hexdigest()[:16]}.yaml"
    if not _path.exists():
        _path.parent.mkdir(parents=True, exist_ok=True)
        _tmp = _path.with_suffix(f".{os.getpid()}.tmp")
        _tmp.write_text(_merged)
        _tmp.replace(_path)
    os.environ.update(INCLPV_CONFIG=str(_path.resolve()))
else:
    os.environ.pop("INCLPV_CONFIG", None)

RESULTS = config["results_dir"]
SYSTEMS_DIR = config["systems_dir"]


def code(stage):
    """The source files a rule runs, derived once from the imports of its stage function
    (``"stages.synthesis_stage"``): editing one of them reruns exactly the rules that run it.
    The answers are kept under .snakemake/inclpv for the package's current sources."""
    return cached_stage_sources(stage, ".snakemake/inclpv")


def system_config(wildcards):
    return str(ALL_SPECS[wildcards.system].path)


def system_files(systems):
    return [str(ALL_SPECS[system].path) for system in systems]


def settings(*sections):
    """The config.yaml sections that a job reads, as a param. Snakemake reruns a job when its
    params change, so editing one section reruns only the stages that read it; the rules do
    not declare config.yaml itself as an input."""
    return {name: config[name] for name in sections}


def kind_settings(*sections):
    """``settings`` for the jobs that run one controller kind; the velocity form's jobs also
    read the velocity section and the analysis grid (its conditions on P)."""
    return lambda wildcards: settings(*sections, *(("velocity", "analysis") if wildcards.kind == VELOCITY else ()))


def artifacts(stage, systems=None):
    """One artifact per system (the paper's by default) and controller kind of a stage,
    e.g. results/synthesis/duffing/incremental.npz."""
    return expand(
        f"{RESULTS}/{stage}/{{system}}/{{kind}}.npz", system=SYSTEMS if systems is None else systems, kind=KINDS
    )


def design_outputs():
    """The artifacts of the design job of one system ({system} left as the wildcard): the
    embedding, synthesis and certificates of each kind, and the observer, with their sidecars."""
    files = [
        f"{RESULTS}/{stage}/{{system}}/{name}" for stage in ("embedding", "synthesis", "certificates") for name in KINDS
    ] + [f"{RESULTS}/synthesis/{{system}}/observer"]
    return [f"{file}{ext}" for file in files for ext in (".npz", ".meta.json")]


def embedding_artifacts(systems=None):
    return artifacts("embedding", systems)


def runs(systems=None, kinds=KINDS, sampled=False):
    """Every simulation run: each system's scenarios, with each controller kind (the paper's two);
    ``sampled``: the sampled-data runs, under results/sampled/."""
    folder = f"{RESULTS}/sampled" if sampled else RESULTS
    return [
        f"{folder}/simulation/{system}/{scenario}/{kind}.csv"
        for system in (SYSTEMS if systems is None else systems)
        for scenario in ALL_SPECS[system].scenarios
        for kind in kinds
    ]


#: The paper's systems whose file declares a sampling: the experiment twin (their sampled-data
#: runs with the three controllers, results/sampled/; workflow/rules/sampled.smk).
SAMPLED = [system for system in SYSTEMS if ALL_SPECS[system].sampling]
#: The examples that declare one: their sampled runs with the standard and the incremental
#: controller, built by the examples target (examples_sampled_metrics).
SAMPLED_EXAMPLES = [system for system in EXAMPLES if ALL_SPECS[system].sampling]
#: The controller kinds of each system's sampled runs.
SAMPLED_KINDS = {**{system: CONTROLLER_KINDS for system in SAMPLED}, **{system: KINDS for system in SAMPLED_EXAMPLES}}


#: The two collections of systems: the paper's (tables gamma, metrics, ...) and the examples
#: (tables examples_gamma, examples_metrics, ...).
COLLECTIONS = {"": SYSTEMS, "examples_": EXAMPLES}
#: Beyond the paper: the velocity-form controller, realized from the incremental synthesis
#: (workflow/rules/velocity.smk; its runs are results/simulation/{system}/{scenario}/velocity.csv).
VELOCITY_METRICS = f"{RESULTS}/tables/velocity_metrics.csv"
#: The systems and controller kinds of each metrics table: the collections', and the velocity
#: target's (the paper's systems with all three kinds).
METRICS_RUNS = {prefix: (systems, KINDS, False) for prefix, systems in COLLECTIONS.items()} | {
    "velocity_": (SYSTEMS, CONTROLLER_KINDS, False),
    "sampled_": (SAMPLED, CONTROLLER_KINDS, True),
    "examples_sampled_": (SAMPLED_EXAMPLES, KINDS, True),
}


def tables(name):
    return [f"{RESULTS}/tables/{name}.{ext}" for ext in ("csv", "md", "tex")]


def table_outputs(name, in_report=True):
    """Named outputs of a table rule: the CSV (in the HTML report) and its renderings."""
    csv = f"{RESULTS}/tables/{name}.csv"
    return {
        "csv": report(csv, caption="../report/table.rst", category="Tables") if in_report else csv,
        "md": f"{RESULTS}/tables/{name}.md",
        "tex": f"{RESULTS}/tables/{name}.tex",
        "meta": f"{RESULTS}/tables/{name}.meta.json",
    }


def designed(wildcards):
    """The synthesis a controller kind is realized from (the velocity form: the incremental one)."""
    return designed_kind(wildcards.kind)


def simulation_inputs(system, kinds):
    """The syntheses (and the observer, for the incremental controller) that the runs of one
    system with ``kinds`` are realized from."""
    inputs = {"synthesis": sorted({f"{RESULTS}/synthesis/{system}/{designed_kind(kind)}.npz" for kind in kinds})}
    if "incremental" in kinds:
        inputs["observer"] = f"{RESULTS}/synthesis/{system}/observer.npz"
    return inputs


def controller_inputs(wildcards):
    """``simulation_inputs`` of one controller kind (a job with wildcards system and kind):
    its synthesis (one path) and, for the incremental controller, the observer."""
    inputs = simulation_inputs(wildcards.system, (wildcards.kind,))
    return inputs | {"synthesis": inputs["synthesis"][0]}


# --- figures (workflow/rules/figures.smk)
import json

from inclpv.workflow.figures import PAPER_FIGURES

FIGURE_OPTIONS = json.dumps(config["figures"])
# the paper's figures of the paper's systems present in systems_dir, and ours of every system
PRESENT_PAPER_FIGURES = [name for name, figure in PAPER_FIGURES.items() if figure.system in SPECS]
FIGURES = PRESENT_PAPER_FIGURES + [f"{s}_{k}" for s in SYSTEMS for k in ("scheduling", "frozen_gain")]
EXAMPLE_FIGURES = [f"{s}_{k}" for s in EXAMPLES for k in ("scheduling", "frozen_gain")]


def figure_files(name, caption, category):
    return {
        "png": report(f"{RESULTS}/figures/{name}.png", caption=f"../report/{caption}.rst", category=category),
        "pdf": f"{RESULTS}/figures/{name}.pdf",
    }


def paper_figure_inputs(wildcards):
    figure = PAPER_FIGURES[wildcards.name]
    return [f"{RESULTS}/simulation/{figure.system}/{figure.scenario}/{kind}.csv" for kind in figure.kinds]


def all_figures(names=None):
    return [
        f"{RESULTS}/figures/{name}.{ext}" for name in (FIGURES if names is None else names) for ext in ("pdf", "png")
    ]


def own_run_figures():
    """Run figures of the systems in systems_dir that have no paper figure (a user's own)."""
    return run_figures([s for s in SYSTEMS if s not in {f.system for f in PAPER_FIGURES.values()}])


def run_figures(systems):
    """One figure per run pair (both controllers) of each system and scenario."""
    return [
        f"{RESULTS}/figures/runs/{system}/{scenario}.{ext}"
        for system in systems
        for scenario in ALL_SPECS[system].scenarios
        for ext in ("pdf", "png")
    ]


# --- notebooks (workflow/rules/notebooks.smk): what each one reads
NOTEBOOK_INPUTS = {
    "embedding": [*embedding_artifacts(), *tables("embedding")],
    "synthesis": [*artifacts("synthesis"), *artifacts("certificates"), *tables("gamma")],
    "simulation": [*runs(), *tables("metrics"), *tables("scheduling")],
    "library": system_files(SYSTEMS),  # designs and simulates with the library itself
}


# --- beyond the paper (workflow/rules/incremental_gain.smk, sweep.smk)
GAIN_SYSTEMS = list(SETTINGS.incremental_gain.systems)


def sweep_chunks():
    """One CSV per sweep job: ``results/sweep/{system}/{kind}/{chunk}.csv``."""
    return [
        f"{RESULTS}/sweep/{system}/{kind}/{chunk}.csv"
        for system in SETTINGS.sweep.systems
        for kind in CONTROLLER_KINDS
        for chunk in range(SETTINGS.sweep.jobs)
    ]


# With `job_server: true` (config.yaml, the default) the jobs of a local run start in
# a job server that has their stages' imports loaded (inclpv.workflow.jobserver); with false, and on a
# cluster, every job is a process of its own. Both give the same artifacts (a test compares them).
from inclpv.workflow import jobserver


onstart:
    if config["job_server"] and workflow.local_exec and not workflow.remote_exec:
        jobserver.start()


onsuccess:
    jobserver.stop()


onerror:
    jobserver.stop()


# --- beyond the paper: the studies' points (scheduling_reduction, sampled, sampling_study,
# design_comparison .smk)
def reduction_system():
    """The system of the config's scheduling_reduction section (one message if there is none)."""
    if "scheduling_reduction" not in config:
        raise WorkflowError("the scheduling_reduction target needs a scheduling_reduction section in config.yaml")
    name = config["scheduling_reduction"]["system"]
    if name not in ALL_SPECS:
        raise WorkflowError(f"scheduling_reduction.system: no system {name!r} (known: {', '.join(ALL_SPECS)})")
    return name


def sampled_run_figures():
    """One figure per sampled run pair (the standard and the incremental controller)."""
    return [
        f"{RESULTS}/sampled/figures/runs/{system}/{scenario}.{ext}"
        for system in SAMPLED
        for scenario in ALL_SPECS[system].scenarios
        for ext in ("pdf", "png")
    ]


def sampling_points():
    study = config.get("sampling_study")
    if study is None:
        return []
    unknown = [system for system in study["systems"] if system not in SPECS]
    if unknown:
        raise WorkflowError(
            f"sampling_study.systems: no systems {unknown} in {SYSTEMS_DIR} (known: {', '.join(SPECS)})"
        )
    return [
        f"{RESULTS}/sampling_study/{system}/{round(1e6 * ts)}us.csv"
        for system in study["systems"]
        for ts in study["sampling_times"]
    ]


def design_points():
    study = config.get("sampling_study")
    if study is None:
        return []
    systems = [system for system in study["systems"] if system in SPECS and SPECS[system].sampled_design]
    points = [
        f"{RESULTS}/design_comparison/{system}/ideal_{round(1e6 * ts)}us.csv"
        for system in systems
        for ts in study["sampling_times"]
    ]
    return points + [
        f"{RESULTS}/design_comparison/{system}/twin_{round(1e6 * SPECS[system].sampling_time)}us.csv"
        for system in systems
        if SPECS[system].sampling
    ]


def results_root(wildcards, output):
    """The results folder as a job's first output names it (behind the local copies' prefix
    where the outputs are in remote storage)."""
    head, _, _ = str(output[0]).partition(f"{RESULTS}/")
    return head + RESULTS
