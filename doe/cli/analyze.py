"""``doe analyze``: regression and ANOVA as Minitab does it, on any CSV of experiments.

It prints what Minitab's session window shows (coded coefficients, model
summary, ANOVA, regression equation, notes) and, with ``--out DIR``, writes
every table as CSV with ``session.txt`` and ``report.pdf``, and the prediction
profiler ``profiler.html`` (:mod:`doe.reporting.profiler`).
"""

from __future__ import annotations

from . import SUBCOMMANDS

import argparse
import re
import sys
from dataclasses import replace

import numpy as np
import pandas as pd

from ..analysis import (analyze, optimize_responses, parse_goal, read_experiments, ridge_analysis, run_context,
                        steepest_path)
from ..analysis.data import factor_coding
from ..analysis.design_matrix import center_points
from ..analysis.factors import coded_frame
from ..analysis.factors import parse_factor
from ..analysis.optimize import REGIONS
from ..analysis.session import session_text
from ..analysis.stepwise import DEFAULT_ALPHA, DIRECTIONS
from ..analysis.terms import MODEL_KEYWORDS
from ..errors import DoeInputError
from ..limits import SIGNIFICANCE
from ..io import OutputFolder, file_sha256
from ..provenance import base_manifest
from . import analyze_robust


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "analyze", help=SUBCOMMANDS["analyze"],
        description="Fit a coded regression model (continuous factors coded -1..+1 between low and high, as the "
                    "worksheet's <factor>_coded columns code them; categorical factors with sum-to-zero "
                    "contrasts, two-level text factors -1/+1; terms named by the factors, body_mass*k4_scale, as "
                    "Minitab names them) to one or more responses of any CSV of experiments, simulated or "
                    "measured, and print the session: coded coefficients, model summary, ANOVA, regression "
                    "equation, notes. With --out DIR, also write every table as CSV, session.txt and report.pdf "
                    "into DIR (DIR/<response>/ for several responses; DIR/optimum.csv with goals), and DIR/profiler.html, a "
                    "prediction profiler (a slider per factor; opens from disk). A "
                    "manifest.json that 'doe run' wrote beside the CSV marks the runs as simulated.",
    )
    parser.add_argument("data", metavar="RUNS.csv", help="table of experiments: one row per run (CSV or Parquet)")
    parser.add_argument("--response", action="append", required=True, metavar="NAME",
                        help="response column; repeat for several responses")
    parser.add_argument("--factors", required=True, metavar="NAME,NAME,...",
                        help="factor columns, lettered A, B, C, ... in this order (I is skipped)")
    parser.add_argument("--model", action="append", default=[], metavar="[RESPONSE=]MODEL",
                        help=f"{', '.join(MODEL_KEYWORDS)} (default: quadratic), or a formula such as "
                             "'~ body_mass * k4_scale + I(body_mass ** 2)' over factor names or letters; "
                             "RESPONSE=MODEL gives one response its own model (repeat)")
    parser.add_argument("--reduce", type=float, default=None, metavar="ALPHA",
                        help="backward elimination at this alpha to remove, keeping the model hierarchical")
    parser.add_argument("--stepwise", choices=DIRECTIONS, default=None,
                        help="stepwise selection among the model's terms: forward, or both (bidirectional)")
    parser.add_argument("--alpha-enter", type=float, default=DEFAULT_ALPHA,
                        help=f"stepwise alpha to enter (default {DEFAULT_ALPHA:g})")
    parser.add_argument("--alpha-remove", type=float, default=DEFAULT_ALPHA,
                        help=f"stepwise alpha to remove (default {DEFAULT_ALPHA:g})")
    parser.add_argument("--include-terms", dest="include_terms", default="", metavar="TERM,TERM",
                        help="terms every stepwise model keeps, Minitab's 'include in every model' (names, "
                             "body_mass*k4_scale, or letters, A*B); was --force, which now means overwrite here as "
                             "in every command")
    parser.add_argument("--factor", action="append", default=[], metavar="NAME=LOW:HIGH|NAME=a,b",
                        help="natural values coded -1 and +1 (default: the worksheet's <factor>_coded columns, "
                             "else the design's range, else the data's minimum and maximum); or the order of a "
                             "text factor's levels (the first of two is coded -1)")
    parser.add_argument("--categorical", default="", metavar="NAME,NAME",
                        help="numeric factors to treat as categorical (text columns are categorical anyway)")
    parser.add_argument("--blocks", default=None, metavar="COLUMN|none",
                        help="the block column (default: the worksheet's Blocks column when it holds several "
                             "blocks); 'none' for no block term")
    parser.add_argument("--covariates", default="", metavar="NAME,NAME",
                        help="numeric columns entered as linear terms only (held at their mean by the optimizer)")
    parser.add_argument("--boxcox", default=None, metavar="auto|LAMBDA",
                        help="Box-Cox transform the response: auto (estimated lambda, rounded to 0.5 when inside "
                             "its 95%% interval) or a given lambda (0: ln y)")
    parser.add_argument("--goal", action="append", default=[],
                        metavar="RESPONSE=min|max|target|range[:LOWER:TARGET:UPPER[:WEIGHT[:IMPORTANCE]]]",
                        help="response optimizer goal (Derringer-Suich desirability); repeat per response; "
                             "empty fields take defaults from the data")
    parser.add_argument("--hold", action="append", default=[], metavar="FACTOR=VALUE",
                        help="hold a factor at a value (natural units, or a level of a categorical factor) "
                             "while the optimizer searches the others; repeat per factor; needs --goal")
    parser.add_argument("--region", choices=REGIONS, default="auto",
                        help="optimizer search region: auto (the design's box: the cube of a factorial, the "
                             "axial box of a CCD), cube, or sphere (radius alpha)")
    parser.add_argument("--path", choices=("ascent", "descent"), default=None,
                        help="the path of steepest ascent or descent (first-order model), or the ridge analysis "
                             "(second-order model), in natural units with the fitted response")
    parser.add_argument("--alpha", type=float, default=0.05,
                        help="significance level of the plots and the intervals (default 0.05)")
    parser.add_argument("--simulated", action="store_true",
                        help="the runs are deterministic simulator output (no pure error); detected from a "
                             "'doe run' manifest.json beside the CSV")
    parser.add_argument("--letters", action="store_true",
                        help="name terms in the tables by factor letters (A*B) instead of factor names")
    parser.add_argument("--no-figures", action="store_true", help="leave the figures out of report.pdf")
    parser.add_argument("--quiet", action="store_true", help="print nothing but errors (with --out)")
    parser.add_argument("--out", default=None, metavar="DIR", help="output folder (default: print only)")
    parser.add_argument("--force", action="store_true",
                        help="write into --out even if it holds files 'doe analyze' did not write (files of other "
                             "names are left alone, a file of the name of one of its outputs is replaced); without "
                             "it such a folder is refused. A rerun removes the files of an earlier "
                             "analysis there that it does not write again")
    # The spelling of the previous release, kept hidden for one release.
    parser.add_argument("--force-out", dest="force", action="store_true", help=argparse.SUPPRESS)
    analyze_robust.add_options(parser)
    parser.set_defaults(func=run)


def _holds(texts) -> dict[str, str]:
    """``{factor: value text}`` of the ``--hold FACTOR=VALUE`` options (the optimizer converts the values)."""
    hold = {}
    for text in texts:
        name, sep, value = str(text).partition("=")
        name, value = name.strip(), value.strip()
        if not sep or not name or not value:
            raise DoeInputError(f"--hold {text!r}: expected FACTOR=VALUE")
        if name in hold:
            raise DoeInputError(f"--hold {name} is given more than once")
        hold[name] = value
    return hold


def run(args) -> int:
    for option in ("alpha", "reduce", "alpha_enter", "alpha_remove"):  # before anything is read or written
        if getattr(args, option) is not None:
            SIGNIFICANCE.check(getattr(args, option), "--" + option.replace("_", "-"))
    folder = None if args.out is None else OutputFolder(args.out, "doe analyze", force=args.force)
    data = read_experiments(args.data)
    context = run_context(args.data)
    factors = _names(args.factors, "--factors")
    responses = list(dict.fromkeys(name.strip() for name in args.response))
    data, factors, responses, robust = analyze_robust.prepare(args, data, context, factors, responses)
    models = _models(args.model, responses)
    ranges, levels, coding = _coding(args, data, context, factors)
    categorical = [name for name in context.categorical if name in factors]
    categorical += _names(args.categorical, "--categorical") if args.categorical.strip() else []
    covariates = _names(args.covariates, "--covariates") if args.covariates.strip() else []
    force = _names(args.include_terms, "--include-terms") if args.include_terms.strip() else []
    blocks = "auto" if args.blocks is None else (None if args.blocks.strip().lower() == "none" else args.blocks)
    goals = [parse_goal(text) for text in args.goal]
    hold = _holds(args.hold)
    if hold and not goals:
        raise DoeInputError("--hold fixes factors for the response optimizer: add --goal RESPONSE=...")
    simulated = args.simulated or context.simulated
    if args.quiet and args.out is None:
        raise DoeInputError("--quiet without --out would print nothing and write nothing: add --out DIR")
    folders = _folders(responses) if args.out is not None else {}

    data_notes = _text_factor_notes(data, factors, categorical, str(args.data))

    def analysis_of(response, model):
        try:
            return analyze(data, response, factors, model, ranges=ranges, categorical=categorical, levels=levels,
                           reduce=args.reduce, alpha=args.alpha, simulated=simulated, blocks=blocks,
                           covariates=covariates, letters=args.letters, boxcox=args.boxcox, stepwise=args.stepwise,
                           alpha_enter=args.alpha_enter, alpha_remove=args.alpha_remove, force=force, coding=coding)
        except DoeInputError as exc:  # a factor read as text is the likelier cause: say so on the same line
            if data_notes:
                raise DoeInputError(f"{exc} (note: {' '.join(data_notes)})") from None
            raise

    analyses = {}
    for response in responses:
        analysis = analysis_of(response, models[response])
        notes = list(data_notes)
        if _inseparable_squares(analysis, models[response]):
            analysis = analysis_of(response, "2fi")
            notes.append(NOTE_QUADRATIC_AS_CTPT)
        analyses[response] = replace(analysis, model_notes=tuple(notes)) if notes else analysis
    paths = {response: _path(analysis, args.path) for response, analysis in analyses.items()} if args.path else {}
    optimum = optimize_responses({r: a.fit for r, a in analyses.items()}, goals, hold=hold, region=args.region,
                                 alpha=args.alpha) if goals else None
    texts = {response: analysis.summary() + _path_text(paths.get(response), args.path)
             for response, analysis in analyses.items()}
    optimum_text = _optimum_text(optimum, factors) if optimum is not None else ""
    robust_text = analyze_robust.text(robust, analyses, simulated)
    if not args.quiet:
        sys.stdout.write("\n".join(texts.values()) + robust_text + ("\n" + optimum_text if optimum_text else ""))
    if args.out is None:
        return 0
    # Every input is validated and fitted: only writing is left.
    from ..reporting.analysis_report import write_analysis_report
    from ..reporting.profiler import write_profiler

    manifest = base_manifest(
        command="doe analyze", input={"file": str(args.data), "sha256": file_sha256(args.data)},
        responses=responses, factors=factors, model=models, reduce_alpha=args.reduce, alpha=args.alpha,
        ranges={name: list(limits) for name, limits in ranges.items()}, coding=coding,
        categorical=sorted(set(categorical)), blocks=args.blocks, covariates=covariates, boxcox=args.boxcox,
        stepwise=args.stepwise, goals=args.goal, region=args.region, letters=args.letters, simulated=simulated,
        taguchi=args.taguchi, noise_factors=robust.noise, noise_sd=robust.noise_sd,
        source_run_key=(context.manifest or {}).get("run_key"))
    presets = context.presets or ("not recorded (no 'doe run' manifest beside the data)" if simulated else
                                  "none: measured data, not simulator output")
    with folder:  # one result set: files of an earlier analysis not written again are removed, manifest last
        for response, analysis in analyses.items():
            where = folder.sub(folders[response])
            profiler = "profiler.html" if not folders[response] else "../profiler.html"
            printouts = [("Response Optimization", optimum_text)] if optimum_text else []
            written = write_analysis_report(analysis, where, title=f"Analysis of {response}",
                                            manifest=manifest, presets=presets, figures=not args.no_figures,
                                            links={profiler: "prediction profiler"}, printouts=printouts)
            # The session as printed, the optimization (which concerns every response) with its notes included.
            where.write_text("session.txt", texts[response] + ("\n" + optimum_text if optimum_text else ""))
            if response in paths:
                where.write_csv("path.csv", paths[response])
            if not args.quiet:
                print(f"{response}: {written['report']}", file=sys.stderr)
        profiler = write_profiler(folder, {r: a.fit for r, a in analyses.items()}, goals, alpha=args.alpha,
                                  title="Prediction profiler: " + ", ".join(responses))
        if not args.quiet:
            print(f"profiler: {profiler}", file=sys.stderr)
        analyze_robust.write(robust, folder)
        if robust_text:
            folder.write_text("robust.txt", robust_text.lstrip("\n"))
        if optimum is not None:
            target = folder.write_csv("optimum.csv", optimum)
            folder.write_csv("optimum_prediction.csv", pd.DataFrame(optimum.attrs["prediction"]))
            if not args.quiet:
                print(f"optimum: {target}", file=sys.stderr)
        folder.manifest.update(manifest)
    return 0


#: The note of a 'quadratic' asked of a two-level design with centre points (see _inseparable_squares).
NOTE_QUADRATIC_AS_CTPT = (
    "Model 'quadratic' fitted as 2fi + Ct Pt: a two-level design with centre points cannot separate its square "
    "terms (each is 1 at the corners, 0 at the centre), so Minitab's centre-point term takes their place.")


def _inseparable_squares(analysis, model: str) -> bool:
    """Whether the default ``quadratic`` met a two-level design with centre points (its squares aliased)."""
    fit = analysis.fit
    if model.strip().lower() != "quadratic" or fit.curvature or not any(t.is_square for t in fit.aliased):
        return False
    design = tuple(f for f in fit.factors if f.name not in fit.covariates)
    return center_points(coded_frame(fit.factors, fit.data), design) is not None


def _text_factor_notes(data, factors, categorical, source: str) -> list[str]:
    """A note for each factor column read as text although nearly every cell is a number (one text cell, or
    numbers with a decimal comma): it is analysed as categorical, which is rarely what was meant."""
    notes = []
    for name in factors:
        if name not in data.columns or name in categorical or pd.api.types.is_numeric_dtype(data[name]):
            continue
        cells = data[name].astype(str).str.strip()
        numeric = pd.to_numeric(cells, errors="coerce").notna()
        comma = cells.str.fullmatch(r"[-+]?\d*,\d+")
        if comma.any() and (numeric | comma).all():
            row = int(np.flatnonzero(comma.to_numpy())[0])
            notes.append(f"{source}: factor {name} is read as text, hence categorical ({cells.nunique()} levels), "
                         f"because its numbers have a decimal comma ({cells.iloc[row]!r}, data row {row + 1}); "
                         "write them with a decimal point to analyse it as numeric.")
        elif numeric.any() and (~numeric).sum() <= max(1, len(cells) // 10):
            row = int(np.flatnonzero(~numeric.to_numpy())[0])
            notes.append(f"{source}: factor {name} is read as text, hence categorical ({cells.nunique()} levels), "
                         f"because of the text cell {cells.iloc[row]!r} (data row {row + 1}) among numbers; "
                         "correct that cell to analyse it as numeric.")
    return notes


def _coding(args, data, context, factors):
    """Ranges and level orders for the fit, and where each factor's coding came from
    (:func:`doe.analysis.data.factor_coding`, the rule the Python ``analyze`` follows too)."""
    ranges, levels = {}, {}
    for text in args.factor:
        name, limits, order = _factor_option(text)
        if order is not None:
            levels[name] = order
        else:
            ranges[name] = limits
    return factor_coding(data, factors, context, ranges=ranges, levels=levels, source=str(args.data),
                         option="--factor")


def _factor_option(text: str):
    """``NAME=LOW:HIGH`` -> (name, (low, high), None); ``NAME=a,b`` -> (name, None, levels)."""
    name, sep, spec = text.partition("=")
    if sep and "," in spec:
        factor = parse_factor(text)
        return factor.name, None, factor.levels
    low, colon, high = spec.partition(":")
    try:
        if not (sep and colon and name.strip()):
            raise ValueError
        return name.strip(), (float(low), float(high)), None
    except ValueError:
        raise DoeInputError(f"--factor {text!r}: expected NAME=LOW:HIGH with numbers, or NAME=a,b for the order "
                            "of a text factor's levels") from None


def _models(texts: list[str], responses: list[str]) -> dict[str, str]:
    """The model of each response: ``--model MODEL`` for all, ``--model RESPONSE=MODEL`` for one."""
    default, own = "quadratic", {}
    for text in texts:
        name, sep, model = text.partition("=")
        if sep and "~" not in name and name.strip() in responses:
            own[name.strip()] = model.strip()
        elif sep and "~" not in name:
            raise DoeInputError(f"--model {text!r}: {name.strip()!r} is not one of the responses "
                                f"({', '.join(responses)})")
        else:
            default = text
    return {response: own.get(response, default) for response in responses}


def _path(analysis, direction: str):
    fit = analysis.fit
    descent = direction == "descent"
    if any(term.is_square for term in fit.terms):
        return ridge_analysis(fit, descent=descent)
    return steepest_path(fit, descent=descent)


def _path_text(path, direction) -> str:
    if path is None:
        return ""
    title = (f"Ridge Analysis ({direction})" if "Radius" in path.columns else f"Path of Steepest {direction.title()}")
    held = path.attrs.get("held") or {}
    notes = ["Beyond the design the fitted response is an extrapolation: confirm it by runs."]
    notes += [f"Held: {', '.join(f'{k} = {v}' for k, v in held.items())}."] if held else []
    return "\n" + session_text({"Path (natural and coded units)": path}, title, notes)


def _optimum_text(optimum, factors) -> str:
    settings = optimum[[name for name in optimum.columns if name in factors]]
    goals = optimum.attrs["goals"]
    solution = optimum.drop(columns=list(settings.columns))
    return session_text({"Solution (settings)": settings, "Responses and desirability": solution,
                         "Prediction at the optimum": pd.DataFrame(optimum.attrs["prediction"])},
                        "Response Optimization: " + ", ".join(f"{g.response} ({g.goal})" for g in goals),
                        optimum.attrs["notes"])


def _names(text: str, option: str) -> list[str]:
    names = [name.strip() for name in text.split(",") if name.strip()]
    if not names:
        raise DoeInputError(f"{option}: give comma-separated column names")
    return names


def _folders(responses: list[str]) -> dict[str, str]:
    """Sub-folder of each response: none for one response; its name (made a safe file name) for several."""
    if len(responses) == 1:
        return {responses[0]: ""}
    folders = {response: re.sub(r"[^A-Za-z0-9._-]+", "_", response).strip("._") for response in responses}
    if len(set(folders.values())) < len(folders) or any(not name for name in folders.values()):
        raise DoeInputError(f"responses {', '.join(responses)} do not give distinct folder names")
    return folders
