"""``looplab reproduce TARGET``: rerun a source's studies and write its report.

Targets are the registry's studies (every ``studies/<source>/entry.py``): each has
``run(args) -> (payload, text)``; a new source registers a study and touches nothing here.
``looplab reproduce all --out results/`` runs every registered study (``--only`` picks some)
into ``results/<name>/`` and writes ``results/index.html`` (and ``index.md``) linking the
reports, with each target's claims score.
"""

from __future__ import annotations

from ..engine.mimo import CHOICES
from .options import nonneg_int, positive_int


def _readings(text: str) -> list[str]:
    """``"delay/consistent,lag/printed"`` -> a list of readings (each checked)."""
    import argparse

    from ..studies.birotor.readings import READINGS, parse

    items = [t.strip() for t in text.split(",")]
    for t in items:
        try:
            parse(t)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{t!r} is not a reading; allowed: {', '.join(READINGS)}") from None
    return items


def _dispatch(args):
    scheduler = getattr(args, "scheduler", None)
    if scheduler is None:
        return _reproduce(args)
    from ..engine.distributed import check_scheduler, use_scheduler
    from .options import OptionError

    try:
        check_scheduler(scheduler)
    except ValueError as exc:
        raise OptionError("scheduler", scheduler, "--" + str(exc)) from None
    # one client for every batch of the study (one LocalCluster for 'local')
    with use_scheduler(scheduler):
        return _reproduce(args)


def _reproduce(args):
    from ..registry import study
    from .options import check_output

    if args.target == ALL:
        return _run_all(args)
    if args.only is not None:
        raise ValueError(f"--only {args.only!r}: only with the target 'all'")
    check_output(args.out or study(args.target).default_out, "--out", kind="dir")
    from ..core import progress

    # bars over the study's batches at a terminal, the study's own lines above them
    with progress.label(f"reproduce {args.target}"), progress.lines_above_bars():
        return _run_study(study(args.target), args)


def _run_study(st, args) -> tuple[dict, str]:
    """``st.run(args)``; under the backend ``"auto"`` (``--backend auto``, or the study's
    default) on the backend that :func:`looplab.engine.auto.begin_study` picks, the loops of an
    interpreted run recorded for the background compile at exit, and the payload's ``backend``
    (what ran) and ``backend_requested`` saying so."""
    import copy
    import inspect

    from ..engine import auto

    requested = getattr(args, "backend", None) or st.default_backend
    if requested != "auto":
        return st.run(args)
    quick = bool(getattr(args, "quick", False))
    with auto.study_auto(st.name, quick, inspect.getfile(type(st))) as ran:
        sub = copy.copy(args)
        sub.backend = ran.backend
        payload, text = st.run(sub)
    if ran.backend == "numba":
        why = "every loop this study binds is in the disk cache"
    elif ran.bindings and auto.background_enabled():
        loops = f"{ran.bindings} loops compile" if ran.bindings > 1 else "loop compiles"
        why = f"interpreted; its {loops} in the background for the next run"
    else:
        why = "interpreted" + ("" if ran.bindings else ": it binds no compiled loop")
    payload = {**payload, "backend": ran.backend, "backend_requested": requested}
    return payload, f"{text}\nbackend: {ran.backend} (auto: {why})" if text else text


#: the target that runs every registered study
ALL = "all"


def _only(text: str | None, names) -> list[str]:
    if text is None:
        return list(names)
    items = [t.strip() for t in text.split(",")]
    for t in items:
        if t not in names:
            raise ValueError(f"--only {text!r}: {t!r} is not a target (allowed: {', '.join(names)})")
    if len(set(items)) != len(items) or not all(items):
        raise ValueError(f"--only {text!r}: give each target once, comma-separated")
    return items


def _run_one(st, name: str, args, out) -> dict:
    """One study of ``reproduce all`` into ``out/name``: its row of the index."""
    import copy
    import sys
    import time

    from ..core import progress
    from ..report.index import claims_score

    sub = copy.copy(args)
    sub.target, sub.out = name, str(out / name)
    if not args.json:
        print(f"looplab reproduce all: {name} -> {sub.out}", file=sys.stderr)
    t0 = time.perf_counter()
    try:
        with progress.label(f"reproduce {name}"):
            payload, _ = _run_study(st, sub)
        err = None
    except Exception as exc:  # one study's failure is a row of the index, not the end of the others
        payload, err = {}, f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"
    return {
        "target": name,
        "summary": st.summary,
        "folder": name,
        "wall_s": time.perf_counter() - t0,
        "error": err,
        "score": claims_score(payload),
    }


def _run_all(args):
    """Every registered study (or those of ``--only``) into ``OUT/<name>/``, then the index."""
    from pathlib import Path

    from ..registry import studies
    from ..report.index import write_index
    from .options import check_output

    reg = studies()
    names = _only(args.only, sorted(reg))
    out = Path(args.out or "results")
    check_output(str(out), "--out", kind="dir")
    for n in names:
        check_output(str(out / n), "--out", kind="dir")
    rows = []
    from ..core import progress

    with progress.lines_above_bars():
        # a bar over the studies at a terminal (each study's batches get bars of their own)
        bar = progress.bar(len(names), progress.enabled(), desc="reproduce all", unit="study")
        try:
            for n in names:
                if bar is not None:
                    bar.set_postfix_str(n)
                rows.append(_run_one(reg[n], n, args, out))
                if bar is not None:
                    bar.update(1)
        finally:
            if bar is not None:
                bar.close()
    from ..report.index import link_to_index

    for r in rows:  # every report links back to the index written next
        link_to_index(out / r["folder"])
    index = write_index(rows, out, quick=bool(getattr(args, "quick", False)))
    failed = [r["target"] for r in rows if r["error"]]
    lines = [f"index: {index['html']} ({len(rows)} targets)"]
    for r in rows:
        sc = r["score"]
        lines.append(
            f"  {r['target']:<16} "
            + (f"FAILED: {r['error']}" if r["error"] else ("no claims" if sc is None else f"{sc['text']}"))
            + f"  ({r['wall_s']:.1f} s)"
        )
    payload = {"index_html": str(index["html"]), "index_md": str(index["md"]), "targets": rows}
    if failed:
        payload["exit_code"] = 1
    return payload, "\n".join(lines)


def register(sub, common) -> None:
    from ..registry import studies

    targets = studies()
    p = sub.add_parser(
        "reproduce",
        parents=[common],
        help="rerun a source's studies and write its report",
        description="Rerun the studies of a source and write its report (report.md, and report.html where "
        "the study writes one), PNG figures and their CSV data. Targets: "
        + "; ".join(f"{k}: {v.summary}" for k, v in targets.items())
        + f"; {ALL}: every target above into OUT/<target>/ and OUT/index.html linking their reports with "
        "each target's claims score (a target that fails is a row of the index, and the exit status is 1).",
    )
    p.add_argument("target", choices=[*sorted(targets), ALL], help="what to reproduce")
    p.add_argument(
        "--out",
        default=None,
        help=f"output folder (default: the target's own, results/TARGET; for {ALL}: results, one folder per target)",
    )
    p.add_argument(
        "--only",
        default=None,
        metavar="NAME,NAME",
        help=f"with {ALL}: run only these targets (comma-separated, each once)",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="local|tcp://HOST:PORT",
        help="hand every study's repeated runs (Monte Carlo batches, perturbed plants, chapter 8's "
        "design points and network seeds) to a Dask cluster: 'local' or a dask-scheduler's address; "
        "the same numbers (README: running a large sweep on a cluster)",
    )
    p.add_argument(
        "--seeds",
        type=positive_int,
        default=None,
        help="noise seeds of the Monte Carlo figures (default: each study's own; birotor 100 under its "
        "default reading, birotor-compare 40, ch07 20)",
    )
    p.add_argument(
        "--other-seeds", type=positive_int, default=20, help="noise seeds under each other reading (default 20)"
    )
    p.add_argument(
        "--euler-seeds",
        type=nonneg_int,
        default=None,
        help="seeds of the Euler/0.016 s headline (default: --other-seeds; 0 skips it)",
    )
    p.add_argument(
        "--readings",
        type=_readings,
        default=None,
        help="comma-separated readings ACTUATOR/GAIN to compare (default: all six; the default reading "
        "is always included)",
    )
    p.add_argument(
        "--backend",
        choices=CHOICES,
        default=None,
        help="numba (compiled), python, or auto: compiled where a previous run of the study (and mode) "
        "left every loop it binds in the disk cache, else interpreted while they compile in the "
        "background for the next run (the same numbers; LOOPLAB_BACKGROUND_COMPILE=0: no background "
        "compile); default: the study's own (numba, or auto where a study's first compiles would "
        "take longer than its runs)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="fewer seeds and shorter sweeps (a first look, and the tests); each study says what it shortens",
    )
    p.set_defaults(func=_dispatch)
