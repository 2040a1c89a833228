"""Running the study scripts of ``studies/`` (installed as ``doe.studies``).

A study is a module with ``run(options: StudyOptions) -> dict[str, Path]``
that writes ``options.out_dir(NAME)``: CSV tables, ``report.pdf`` and
``manifest.json``. :func:`run_study` runs one by name; :func:`reproduce` runs
them all, the main job of the README.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

from ..errors import DoeInputError
from ..io import MANIFEST, OutputFolder, check_name_component, check_output_file, real_subfolder
from ..provenance import base_manifest
from ..model.segments import AXES_SOURCES, UNIT_PRESETS, check_axes_source, check_units

#: Every study, in the order ``doe reproduce`` runs them.
STUDY_NAMES = ("paper_tables", "paper_mass", "paper_stiffness", "paper_damping", "factorial",
               "response_surface", "sensitivity", "seat_cushion", "robust_seat", "model_robustness")
DEFAULT_AXES, DEFAULT_UNITS = "published", "paper"
#: The three model choices every study can run under (``StudyOptions(preset=...)``).
MODEL_CHOICES = ("paper", "si", "calibrated")


@dataclass(frozen=True)
class StudyOptions:
    """What every study takes: where to write, the model presets, and the size of its grids.

    ``quick`` shrinks the frequency grids and designs (for tests and checks)
    and writes to ``results/<study>-quick/``, so that it never replaces a full
    study's results; ``log_frequency`` draws the response-curve figures on a
    log axis; the default presets are the paper's own (Table 7 semi-axes, the
    ``paper`` unit reading). A study run with other presets writes to
    ``results/<study>-<axes>-<units>/`` (``...-quick`` when quick), so that it
    never overwrites the default. ``force`` writes into a folder holding files
    the study did not write (files of other names are left alone, a file of the
    name of one of its outputs is replaced; without it such a folder is refused).
    ``results_index``: the study is one of ``doe reproduce``'s, whose
    ``out_root/index.html`` its page links up to (a study run alone has none).

    ``preset`` names a preset of factor values (:mod:`doe.experiment.presets`:
    ``calibrated``, or a JSON path); it brings its own axes and units (a
    non-default ``axes``/``units`` that disagrees is refused) and the study
    writes ``results/<study>-<preset>/``. ``preset="paper"`` or ``"si"`` is
    the same as ``units=`` that preset. So the three model choices of the
    README are ``StudyOptions(preset=p)`` for ``p`` in :data:`MODEL_CHOICES`.
    """

    out_root: Path = Path("results")
    axes: str = DEFAULT_AXES
    units: str = DEFAULT_UNITS
    quick: bool = False
    fmin_hz: float = 0.5
    fmax_hz: float = 20.0
    log_frequency: bool = False
    extra: dict = field(default_factory=dict)
    preset: str | None = None
    force: bool = False
    results_index: bool = False

    def __post_init__(self):
        check_axes_source(self.axes)
        check_units(self.units)
        object.__setattr__(self, "out_root", Path(self.out_root))
        if self.preset is not None:
            from ..experiment.presets import resolve_model_presets

            loaded, axes, units = resolve_model_presets(self.preset, self.axes, self.units)
            object.__setattr__(self, "axes", axes)
            object.__setattr__(self, "units", units)
            object.__setattr__(self, "preset", None if loaded is None else str(self.preset))
        if not (0 < self.fmin_hz < self.fmax_hz):
            raise DoeInputError(f"frequency band {self.fmin_hz:g}-{self.fmax_hz:g} Hz must have 0 < fmin < fmax")
        object.__setattr__(self, "_setup", None)
        self.setup  # every choice of the bodies validated now, before any study runs

    @property
    def setup(self):
        """The :class:`doe.experiment.setup.Setup` of these options (the paper's model under the preset,
        axes, units and band), made once; every run of a study takes it whole."""
        if self._setup is None:
            from ..experiment.setup import make_setup

            object.__setattr__(self, "_setup", make_setup(preset=self.preset, axes=self.axes, units=self.units,
                                                          fmin_hz=self.fmin_hz, fmax_hz=self.fmax_hz))
        return self._setup

    @property
    def curve_points(self) -> int:
        """Frequency points of the response-curve figures."""
        return 60 if self.quick else 400

    def out_dir(self, name: str) -> Path:
        if self.preset_obj is not None:  # the name comes from a preset file: one safe path component
            folder = f"{name}-{check_name_component(self.preset_obj.name, f'preset {self.preset} name')}"
        elif (self.axes, self.units) == (DEFAULT_AXES, DEFAULT_UNITS):
            folder = name
        else:
            folder = f"{name}-{self.axes}-{self.units}"
        return real_subfolder(self.out_root, f"{folder}-quick" if self.quick else folder)

    def output_folder(self, name: str) -> OutputFolder:
        """The study's :class:`doe.io.OutputFolder` (checked now; written by :func:`write_study`)."""
        return OutputFolder(self.out_dir(name), f"study {name}", force=self.force)

    @property
    def preset_obj(self):
        """The :class:`doe.experiment.presets.Preset` named by ``preset``, or None."""
        return self.setup.preset

    @property
    def presets(self) -> str:
        return self.setup.presets_line()

    def body_models(self, subjects="paper"):
        """The bodies of ``subjects`` under the setup (its axes, units and preset)."""
        setup = self.setup if isinstance(subjects, str) and subjects == "paper" else self.setup.replace(subjects=subjects)
        return setup.reference_bodies()

    def run_setup(self, **changes):
        """The setup of a study's design runs: this one with ``changes`` (a reference subject, say)."""
        return self.setup.replace(**changes) if changes else self.setup

    def manifest(self, study: str, **fields) -> dict:
        options = {k: str(v) if isinstance(v, Path) else v for k, v in asdict(self).items()
                   if k != "results_index"}  # where the page links up to, not how the numbers were made
        preset = self.preset_obj
        if preset is not None:
            fields.setdefault("preset", preset.manifest_entry())
        return base_manifest(study=study, options=options, presets=self.presets, setup=self.setup.record(), **fields)


def write_study(report, options: StudyOptions, name: str, model_options: StudyOptions | None = None,
                **manifest_fields) -> dict[str, Path]:
    """Write a study's report (PDF, CSV tables, figures, HTML) and its ``manifest.json``; returns every path.

    The manifest records the report's title and question, for the index of
    every study (:func:`reproduce`). ``model_options``: the options the
    numbers were computed under, when a study runs its own preset (the
    manifest records those; the folder stays that of ``options``). Every study
    report gets the validation page here
    (:func:`doe.reporting.validation_page.add_validation_page`: the paper's nine
    subjects under the presets the numbers were computed under, against ISO 5982
    and the measured AM band); its one-line status goes on page 1 and into the
    manifest.
    """
    from ..reporting.validation_page import add_validation_page

    from .findings import conclusion

    computed = model_options or options
    page = add_validation_page(report, computed.body_models(), label=computed.preset or computed.units,
                               preset=computed.preset_obj)
    if report.findings is not None and not report.conclusion:
        report.conclusion = conclusion(report.findings)
    manifest_fields.setdefault("validation_status", page.status)
    manifest = (model_options or options).manifest(name, title=report.title, question=report.question,
                                                   conclusion=report.conclusion or None, **manifest_fields)
    # One coherent result set (doe.io.OutputFolder): files an earlier run of the study wrote and this one
    # did not are removed, and the manifest, listing every file, is written last.
    with options.output_folder(name) as folder:
        up = ("../index.html", "All studies") if options.results_index else None
        paths = report.write(folder, links={"manifest.json": "manifest"}, up=up)
        folder.manifest.update(manifest)
    paths["manifest"] = folder.path / MANIFEST
    return paths


def check_study_name(name: str) -> str:
    if name not in STUDY_NAMES:
        raise DoeInputError(f"unknown study {name!r}; choose one of {', '.join(STUDY_NAMES)}")
    return name


def study_module(name: str):
    return importlib.import_module(f"doe.studies.{check_study_name(name)}")


def study_model_options(name: str, options: StudyOptions) -> StudyOptions:
    """The options a study computes its numbers under: its module's ``model_options(options)`` where it
    chooses its own preset (``seat_cushion`` runs under ``si`` unless a preset is asked for), else
    ``options``; made (and so validated) here, so that ``doe reproduce`` refuses a bad setup before the
    first study starts."""
    own = getattr(study_module(name), "model_options", None)
    return own(options) if own is not None else options


def run_study(name: str, options: StudyOptions = StudyOptions()) -> dict[str, Path]:
    """Run one study; returns the paths it wrote (``report`` is the PDF). Its folder and setup are checked
    first."""
    options.output_folder(check_study_name(name))
    study_model_options(name, options)
    return study_module(name).run(options)


def reproduce(options: StudyOptions = StudyOptions(), names=STUDY_NAMES, log=sys.stderr) -> dict[str, dict]:
    """Run every study in turn, logging each one's time, then write ``<out>/index.html``; returns ``{study: paths}``.

    The index links every study's page with its findings, figures and tables
    (:func:`doe.reporting.html.write_results_index`); ``written["index"]`` is
    not a study, so the returned dict holds the studies only.
    """
    from ..reporting.html import check_results_index, write_results_index

    written = {}
    start = time.perf_counter()
    options = replace(options, results_index=True)  # each study's page links up to the index written last
    for name in names:  # every folder and every study's setup is checked before the first study runs
        options.output_folder(check_study_name(name))
        study_model_options(name, options)
    check_output_file(options.out_root / "index.html", "--out (its index.html)")
    check_results_index(options.out_root, options.force)
    for i, name in enumerate(names, 1):
        t0 = time.perf_counter()
        print(f"[{i}/{len(names)}] {name} ...", file=log, flush=True)
        written[name] = run_study(name, options)
        print(f"[{i}/{len(names)}] {name} done in {time.perf_counter() - t0:.1f} s", file=log, flush=True)
    index = write_results_index(options.out_root, written, title="Results", presets=options.presets)
    print(f"all {len(names)} studies done in {time.perf_counter() - start:.1f} s; index: {index}", file=log,
          flush=True)
    return written


def add_study_options(parser) -> None:
    parser.add_argument("--out", default="results", metavar="DIR",
                        help="root folder; each study writes DIR/<study>/ (default: results)")
    parser.add_argument("--axes", choices=AXES_SOURCES, default=DEFAULT_AXES,
                        help="semi-axes source (default: published, the paper's Table 7)")
    parser.add_argument("--units", choices=tuple(UNIT_PRESETS), default=DEFAULT_UNITS,
                        help="unit preset (default: paper, Tables 10-13 read as N/m and N s/m)")
    parser.add_argument("--quick", action="store_true",
                        help="reduced grids and designs (seconds, for checks), written to DIR/<study>-quick/")
    parser.add_argument("--log-frequency", action="store_true", help="response-curve figures on a log frequency axis")
    parser.add_argument("--preset", default=None, metavar="NAME|PATH",
                        help="named preset of model-factor values (calibrated, or a preset JSON file; paper and si "
                             "are the unit presets); writes DIR/<study>-<preset>/")
    parser.add_argument("--force", action="store_true",
                        help="write into a study folder even if it holds files the study did not write: files of "
                             "other names are left alone, a file of the name of one of its outputs is replaced "
                             "(doe reproduce: also an index.html doe did not write)")


def options_from_args(args) -> StudyOptions:
    return StudyOptions(out_root=Path(args.out), axes=args.axes, units=args.units, quick=args.quick,
                        log_frequency=args.log_frequency, preset=getattr(args, "preset", None),
                        force=getattr(args, "force", False))


def script_main(name: str, run, argv=None) -> int:
    """Entry point of a study script: ``python studies/NAME.py [--axes ...] [--units ...] [--quick] [--out DIR]``.

    ``run`` is the script's own ``run(options)``, so a new study works before
    it is added to :data:`STUDY_NAMES`.
    """
    parser = argparse.ArgumentParser(prog=f"{name}.py", description=sys.modules[run.__module__].__doc__)
    add_study_options(parser)
    args = parser.parse_args(argv)
    try:
        paths = run(options_from_args(args))
    except DoeInputError as exc:
        print(f"{name}: error: {exc}", file=sys.stderr)
        return 2
    print(paths["report"])
    return 0
