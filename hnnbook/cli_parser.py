"""The command line's parser, exit codes and version, with nothing heavy imported: what
``python -m hnnbook --help`` and ``--version`` need (:mod:`hnnbook.__main__` answers those from
here at once; :mod:`hnnbook.cli` builds the same parser with the experiments' names)."""

from __future__ import annotations

import argparse
import os


def package_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("hnnbook")
    except PackageNotFoundError:
        return "unknown (not installed)"


#: Exit codes of ``python -m hnnbook`` (also in the README).
EXIT = {"ok": 0, "problems": 1, "usage": 2, "store": 3, "diverged": 4, "interrupted": 130}


class Parser(argparse.ArgumentParser):
    """argparse with the book's one-line errors: the message and where the usage is, exit code 2."""

    def error(self, message: str):
        self.exit(EXIT["usage"], f"{self.prog}: error: {message} (see {self.prog} --help)\n")


EPILOG = ("exit codes: 0 done; 1 verify found problems (each bad file named); 2 bad arguments, configuration, "
           "environment or cluster; 3 an unusable store or a bad artifact; 4 a training diverged; 130 interrupted "
           "(every model finished so far is kept)")


def parser(experiments=None, devices=None) -> argparse.ArgumentParser:
    """The whole command line; ``experiments`` and ``devices`` name the allowed values in
    ``reproduce --help`` (None: what the top-level help needs, which shows neither)."""
    parser = Parser(prog="python -m hnnbook", epilog=EPILOG,
                     description="Regenerate, check and execute the matched-integrator HNN book.")
    parser.add_argument("--version", action="version", version=f"hnnbook {package_version()}")
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="list the stored experiments and what each trains",
                   description="List every stored experiment: how many trainings it needs, how many of them the "
                               "store holds, and what it is (its first sentence).")
    rep = sub.add_parser("reproduce", help="regenerate the committed artifacts", epilog=EPILOG,
                         description="Train what the store lacks (in parallel), then evaluate every named "
                                     "experiment; what is stored is not repeated, so an interrupted run resumes.")
    rep.add_argument("experiments", nargs="*", metavar="EXPERIMENT",
                     help=f"any of {', '.join(experiments)} (default: all)" if experiments else
                     "a stored experiment (python -m hnnbook list names them; default: all)")
    rep.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="parallel trainings (default: cores)")
    rep.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                     help="run the trainings on this Dask distributed scheduler (pip install -e '.[dask]'); "
                          "each worker is proven to run this code's arithmetic first")
    rep.add_argument("--device", default="cpu", choices=devices,
                     help="train on cpu (the book's results) or cuda (optional; other results, under their own keys)")
    rep.add_argument("--prune", action="store_true",
                     help="afterwards, list the store's own files that no current experiment uses and remove them "
                          "when no profile's experiments read them (never a file the store did not name)")
    rep.add_argument("--yes", action="store_true", help="with --prune: remove the listed files even where another "
                                                        "profile's experiments read them")
    rep.add_argument("--dry-run", action="store_true",
                     help="train, evaluate and remove nothing: list what each experiment would train and how long "
                          "it would take by the stored sidecars' training times (with --prune, also what it would "
                          "remove)")
    ver = sub.add_parser("verify", help="check every committed artifact; exit 1 naming each bad file", epilog=EPILOG,
                         description="Check every artifact the experiments need (present, checksum, key, sidecar) "
                                     "without training; exit 1 naming each bad file and the command that fixes it.")
    ver.add_argument("--retrain", action="store_true",
                     help="also retrain the seed-42 pendulum models (1-2.5 min on 2 quiet cores) and check them "
                          "against the reproduction promise that applies on this machine")
    ver.add_argument("--reevaluate", nargs="*", metavar="EXPERIMENT",
                     help="also evaluate the named stored results (default: all) again from their stored models, "
                          "in a scratch store, and compare every array bit for bit (the check that a refactor "
                          "kept the numbers; all of them: 67-126 min of evaluation on the CPUs with AVX-512 seen, "
                          "more without, spread over --jobs processes, 39-73 min with --jobs 2 there; name the "
                          "experiments a change touches to check those alone, or see --fresh-seeds)")
    ver.add_argument("--fresh-seeds", type=int, metavar="K",
                     help="with --reevaluate: score each 1,000-orbit fresh set (data_draws, kepler_draws, roundoff, "
                          "ladder_pendulum: most of the time) by the models of the first K seeds alone and compare "
                          "those seeds' fresh-set arrays; every other array is compared whole (default: every seed; "
                          "1: 12 min with --jobs 2 on a Zen 5 EPYC, 33 on an AVX2 EPYC)")
    ver.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                     help="with --reevaluate: experiments evaluated in parallel, as reproduce evaluates them "
                          "(default: cores)")
    nbs = sub.add_parser("notebooks", help="write and execute the paired .ipynb of each chapter",
                         description="Write each chapter's paired .ipynb from its .md and execute it, overwriting "
                                     "the committed notebooks (chapters/*.ipynb). Full profile only: refused under "
                                     "another HNNBOOK_PROFILE, whose outputs must not enter the book.")
    nbs.add_argument("chapters", nargs="*", metavar="CHAPTER", help="chapter stems, e.g. 03_long_horizon (default: all)")
    pdf = sub.add_parser("pdf", help="print the built HTML book into one PDF, a bookmark per page",
                         description="Print every page of the built HTML book (run `jupyter-book build .` first), in "
                                     "the table of contents' order, with Chromium (maths typeset), into one PDF with a "
                                     "bookmark per page; executes nothing (needs the browser extra: playwright, pypdf "
                                     "and Debian's chromium).")
    pdf.add_argument("--html", default="_build/html", help="the HTML build to print (default: _build/html)")
    pdf.add_argument("--out", default="_build/pdf/hnnbook.pdf", help="the PDF to write (default: _build/pdf/hnnbook.pdf)")
    sub.add_parser("jupyter-settings", help="make a double-click in this environment's JupyterLab open a chapter's "
                                            ".md as a notebook, and its saves keep off the committed book (part of "
                                            "the README's install)",
                   description="Write this environment's JupyterLab setting that opens a chapter's .md as a notebook "
                               "on a double-click, and its Jupyter server's pre-save hook that sends a save of a "
                               "chapter run under another profile or with changed settings to _scratch/ instead of "
                               "the committed chapter (part of the README's install; needs JupyterLab).")
    return parser
