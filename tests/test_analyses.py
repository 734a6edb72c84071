"""hnnbook.analyses: the shared table helpers, and every chapter's report on its stored result."""

import numpy as np
import pytest

from hnnbook.analyses.tables import bootstrap_ratio


def test_bootstrap_ratio_brackets_the_mean():
    """The bootstrap interval contains the mean per-seed ratio and is a point for equal ratios."""
    m, lo, hi = bootstrap_ratio(np.array([2.0, 4.0, 6.0]), np.array([1.0, 1.0, 1.0]))
    assert lo <= m <= hi and m == 4.0
    m, lo, hi = bootstrap_ratio(np.array([3.0, 6.0]), np.array([1.0, 2.0]))
    assert m == lo == hi == 3.0


def test_the_early_horizon_is_the_papers_t5_where_evaluated():
    from hnnbook.analyses.tables import early_index

    assert early_index([2.0, 5.0, 100.0]) == 1 and early_index([2.0, 5.0]) == 0 and early_index([1.0, 2.0]) == 0


CHAPTER_SLUGS = {path.stem.split("_", 1)[1]: path for path in
                 sorted(__import__("pathlib").Path(__file__).parents[1].joinpath("chapters").glob("[0-9]*.md"))}


@pytest.mark.slow
def test_every_chapter_analysis_is_named_like_its_chapter_and_glues_under_its_slug():
    """One analysis module per results chapter, named like it; every value it glues is
    ``<slug>.<key>``, and every glue reference in a chapter's prose names its own slug."""
    import re

    from hnnbook import analyses
    from hnnbook.scorecard import SCORED, front_page

    for ch in SCORED:
        module = ch.analysis
        assert module.SLUG in CHAPTER_SLUGS and ch.stem == f"{ch.stem[:2]}_{module.SLUG}", module.__name__
        assert module.__name__ == f"hnnbook.analyses.{module.SLUG}"
        report = module.report(*ch.inputs())
        assert report.slug == module.SLUG and all(n.startswith(module.SLUG + ".") for n in report.glue_names)
    for slug, path in CHAPTER_SLUGS.items():
        refs = re.findall(r"\{glue:text\}`([\w.]+?)(?::[^`]*)?`", path.read_text())
        assert all(r.startswith(slug + ".") for r in refs), (path.name, refs)
        if refs and slug == "intro":  # the front page glues the scorecard's counts (their names need no data)
            glued = set(front_page([]).glue_names)
        elif refs:
            glued = set(getattr(analyses, slug).report(*{c.analysis.SLUG: c.inputs for c in SCORED}[slug]()).glue_names)
            assert set(refs) <= glued, (path.name, set(refs) - glued)


def test_analyses_import_no_data_models_or_experiment_internals_and_read_no_file():
    """An analysis is a function of results: it imports neither the data, the models, training,
    the store, the studies nor any experiment module (``from hnnbook import store`` counted too),
    nor anything that reads a file, and calls no ``open`` or ``read_text``."""
    import ast
    import pathlib

    banned = ("hnnbook.data", "hnnbook.models", "hnnbook.experiments", "hnnbook.training", "hnnbook.store",
              "hnnbook.studies", "json", "pathlib", "os", "io", "pickle")
    # the one exception: setup_values counts a model's parameters by building it from its config
    # (no file, no training), until a model kind declares its own count
    allowed = {("tables.py", "hnnbook.models")}
    for path in pathlib.Path(__file__).parents[1].joinpath("hnnbook", "analyses").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] + [f"{node.module}.{a.name}" for a in node.names]
                     if isinstance(node, ast.ImportFrom) else [])
            for n in names:
                assert (path.name, n) in allowed or not any(n == b or n.startswith(b + ".") for b in banned), \
                    f"{path.name} imports {n}"
            if isinstance(node, ast.Call):
                f = node.func
                called = f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else ""
                assert called not in {"open", "read_text", "read_bytes", "load", "loadtxt"}, f"{path.name} calls {called}"


def test_the_lnn_scans_table_reads_every_scan_as_measured(tmp_path):
    """Each scan file's rows, in order, with the protocol's rate where a scan recorded none, an
    initialisation column only where the scan scaled it, and — where a column was not recorded."""
    import json

    from hnnbook import studies
    from hnnbook.analyses import baselines as A

    row = {"guard": 0.01, "val_first": 1.5, "val_min": 0.25, "val_last": 0.3, "guard_active": 0.5}
    files = {"lnn_guard.json": {"epochs": 15, "rows": [row]},
             "lnn_guard_kepler.json": {"system": "kepler", "epochs": 15, "rows": [row | {"median_min_eig": 0.002}]},
             "lnn_guard_kepler_lr.json": {"system": "kepler", "epochs": 15, "book_lr": 1e-3,
                                          "rows": [row | {"lr": 1e-4}]},
             "lnn_init.json": {"system": "kepler", "epochs": 20,
                               "rows": [row | {"a": 3.0, "h": 2.0, "init": {"definite": 0.16}}]}}
    for name, d in files.items():
        (tmp_path / name).write_text(json.dumps(d))
    t = A.guard_scans(studies.lnn_scans(tmp_path))
    assert [r[:3] for r in t.rows] == [("pendulum", "0.001", "default"), ("kepler", "0.001", "default"),
                                       ("kepler", "0.0001", "default"), ("kepler", "0.001", "a = 3, h = 2")]
    assert [r[-2:] for r in t.rows] == [("—", "—"), ("2.0 × 10⁻³", "—"), ("—", "—"), ("—", "16%")]
    assert t.rows[0][3:7] == ("0.01", "1.50", "0.250", "50%") and "15, 20 epochs" in t.caption


def test_setup_values_read_the_protocol_and_architecture_from_the_config():
    """The facts a chapter's prose names come from its config: the paper's Hénon-Heiles setup
    gives its seeds, split, energies and parameter counts, and a changed setting changes them."""
    import dataclasses

    from hnnbook import config as C
    from hnnbook.analyses.tables import setup_values

    cfg = C.henon_heiles()
    v = setup_values(cfg)
    assert (v["seeds"], v["seed_first"], v["seed_last"], v["epochs"], v["split"], v["n_test"]) == (5, 42, 46, 300,
                                                                                                    "70/15/15", 15)
    assert (v["e_min"], v["e_max"], v["dt"], v["t_end"], v["horizon"]) == (0.05, 0.16, 0.01, 10.0, max(cfg.horizons))
    assert (v["arch_mlp"], v["params_mlp"], v["params_hnn"], v["params_separable_hnn"]) == (
        "4→64→64→64→4", "8,900", "8,705", "8,642")
    changed = dataclasses.replace(cfg, seeds=(7, 9), train=dataclasses.replace(cfg.train, epochs=3),
                                  data=dataclasses.replace(cfg.data, n_trajectories=20))
    w = setup_values(changed)
    assert (w["seeds"], w["seed_first"], w["seed_last"], w["epochs"], w["split"], w["trajectories"]) == (
        2, 7, 9, 3, "14/3/3", 20)
    assert "e_min" not in setup_values(C.pendulum())


def test_no_paper_number_is_typed_in_a_claim_statement_or_note():
    """A claim's or sanity check's statement, and a note, read the paper's numbers from
    hnnbook.paper (f-string fields), never type them: no literal part of a Claim's or Sanity's first
    argument, or of a ``note=``, holds a decimal, an exponent or a ×."""
    import ast
    import pathlib
    import re

    typed = re.compile(r"\d\.\d|\de-?\d|\d×")

    def literal(node) -> str:
        parts = node.values if isinstance(node, ast.JoinedStr) else [node]
        return "".join(p.value for p in parts if isinstance(p, ast.Constant) and isinstance(p.value, str))

    found, seen = [], 0
    for path in pathlib.Path(__file__).parents[1].joinpath("hnnbook", "analyses").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) in ("Claim", "Sanity") and node.args:
                texts = [node.args[0]] + [k.value for k in node.keywords if k.arg == "note"]
                seen += 1
                found += [f"{path.name}:{node.lineno}: {literal(t)[:60]}" for t in texts if typed.search(literal(t))]
    assert seen >= 55 and found == []  # every chapter's claims and sanity checks were read
    assert typed.search("the HNN reduces mean trajectory MSE at T = 100 by 15.8×")  # what it catches


def test_a_label_of_our_seed_names_the_seed_the_config_holds():
    """The Verlet tables and checks name our first seed from the config, so after the seeds change no
    label of ours still says seed 42 (the paper's one seed keeps its name where the paper's value is)."""
    import dataclasses

    from hnnbook import config as C
    from hnnbook import experiments
    from hnnbook.analyses import long_horizon, verlet_diagnostic
    from hnnbook.experiments.skeleton import Result

    res = experiments.pendulum.run(C.pendulum())
    moved = Result(config=dataclasses.replace(res.config, seeds=tuple(s + 2 for s in res.config.seeds)),
                   arrays=res.arrays, layout=res.layout)
    vd = verlet_diagnostic.report(moved)
    assert vd.tables["drift"].headers[1:4] == ("B+RK4 s44", "B+Verlet s44", "Verlet/RK4 s44")
    assert all("seed-44" in c.quantity and "seed-42" not in c.quantity for c in vd.claims)
    assert vd.values["seed_first"] == 44
    lh = long_horizon.report(moved, experiments.protocol.run(C.pendulum()))
    assert lh.tables["verlet"].headers[1:3] == ("B + Verlet, seed 44 (ours)", "B + Verlet, seed 42 (paper)")


def _reseeded(obj, shift: int):
    """``obj`` (a result, a config, a tuple or dict of them) with every experiment's seeds moved by
    ``shift``: the same arrays under another config's labels."""
    import dataclasses

    from hnnbook.config import ExperimentConfig

    if isinstance(obj, ExperimentConfig):
        obj = dataclasses.replace(obj, seeds=tuple(s + shift for s in obj.seeds))
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        moved = {f.name: _reseeded(getattr(obj, f.name), shift) for f in dataclasses.fields(obj) if f.init}
        moved = {k: v for k, v in moved.items() if v is not getattr(obj, k)}
        return dataclasses.replace(obj, **moved) if moved else obj
    if isinstance(obj, tuple):
        out = tuple(_reseeded(x, shift) for x in obj)
        return out if any(a is not b for a, b in zip(out, obj, strict=True)) else obj
    if isinstance(obj, dict):
        return {k: _reseeded(v, shift) for k, v in obj.items()}
    return obj


@pytest.mark.slow
def test_no_label_of_ours_names_a_seed_the_config_does_not_hold():
    """Issue 32: every chapter's report, run on its stored results relabelled to seeds 52–56 (the
    config's seeds moved by 10), names none of 42–46 in a table's caption, header or cell of ours
    (a column headed "paper" keeps the paper's seed 42), a check's quantity or note, or a glued
    text; and the relabelled seeds do appear where a seed is named."""
    import re

    from hnnbook.scorecard import SCORED

    old = re.compile(r"\b(?:seeds?|s)[ -]?4[2-6]\b|42[–-]46")
    new = re.compile(r"\b(?:seeds?|s)[ -]?5[2-6]\b|52[–-]56")
    found, named = [], 0
    for ch in SCORED:
        report = ch.analysis.report(*_reseeded(ch.inputs(), 10))
        # (where, text, whether a mention of the paper there may name its seed 42)
        texts = [(f"{name}: caption", t.caption, True) for name, t in report.tables.items()]
        for name, t in report.tables.items():
            texts += [(f"{name}: header", h, False) for h in t.headers if "paper" not in h]
            texts += [(f"{name}: {h}", c, False) for r in t.rows for h, c in zip(t.headers, r, strict=True)
                      if "paper" not in h]
        texts += [(f"claim {c.quantity[:30]}", c.quantity, False) for c in report.claims]
        texts += [(f"claim note {c.quantity[:30]}", c.note or "", True) for c in report.claims]
        texts += [(f"value {k}", v, False) for k, v in report.values.items() if isinstance(v, str)]
        found += [(ch.stem, where, text) for where, text, paper in texts
                  if old.search(text) and not (paper and "paper" in text)]
        named += sum(bool(new.search(text)) for _, text, _ in texts)
    assert found == [], found[:5]
    assert named >= 5  # the labels that name a seed (the Verlet tables and checks) name the new ones


def test_a_finding_that_names_a_verdict_reads_it_from_the_check():
    """Issue 29, item 6: in a chapter's findings (its admonitions), a sentence that names a verdict
    ("reproduced", "inconclusive", "supported", ...) glues it or the counts it comes with, so the
    prose cannot keep a verdict its check has moved away from; a typed one is named here."""
    import pathlib
    import re

    words = re.compile(r"\b(not reproduced|reproduced|reproduces|inconclusive|contradicted|contradicts|supported|"
                       r"supports|same direction)\b", re.I)
    typed = []
    for path in sorted(pathlib.Path(__file__).parents[1].joinpath("chapters").glob("*.md")):
        for block in re.findall(r"```\{admonition\}(.*?)```", path.read_text(), flags=re.S):
            for sentence in re.split(r"(?<=[.!?])\s+(?=[A-Z*])", " ".join(block.split())):
                if words.search(sentence) and "{glue:text}" not in sentence:
                    typed.append(f"{path.name}: {sentence[:120]}")
    assert typed == [], typed
    assert words.search("the check is inconclusive") and not words.search("it holds fixed")


@pytest.mark.slow  # 15 s: the statistics chapter's report twice
def test_the_scorecard_reads_the_same_claims_without_what_no_claim_reads():
    """A chapter's ``claims_only`` keywords leave tables out of the report the scorecard collects
    (the statistics chapter's coverage study, 8 s of the front page), never a claim: its claims
    are the chapter's, check for check."""
    from hnnbook.scorecard import SCORED

    chapters = [ch for ch in SCORED if ch.claims_only]
    assert [ch.stem for ch in chapters] == ["13_statistics"]
    for ch in chapters:
        inputs = ch.inputs()
        full, lean = ch.analysis.report(*inputs), ch.analysis.report(*inputs, **dict(ch.claims_only))
        assert lean.claims == full.claims and "coverage" in full.tables and "coverage" not in lean.tables


def test_a_chapter_refuses_claims_only_keywords_its_report_does_not_take():
    from hnnbook import analyses as A
    from hnnbook.scorecard import Chapter

    # a keyword another chapter's report takes; one no report takes; a name without its value
    for analysis, bad in ((A.method, (("coverage", False),)), (A.statistics, (("cover", False),)),
                          (A.statistics, ("coverage",))):
        with pytest.raises(ValueError, match=r"Chapter\.claims_only=.* is invalid: allowed \(name, value\) pairs"):
            Chapter("13_statistics", "Statistics", "beyond", analysis, lambda: (), claims_only=bad)
    assert Chapter("13_statistics", "S", "beyond", A.statistics, lambda: (), claims_only=(("coverage", False),))
