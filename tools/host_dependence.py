"""Which host settings change the book's bits: the fingerprint under every CPU path a library can be told to take.

Runs :func:`hnnbook.reproduction.fingerprint` (pendulum data, two epochs of MLP and HNN on the
NumPy engine, an HNN rollout with its true energy, the exact pendulum solution) in a fresh process
per setting and compares each digest with the default's. OPENBLAS_CORETYPE is varied only where the
machine has not set it (some machines need their value: ../.library/env notes). Writes
``tools/results/host_dependence.json`` and prints a table.

    python tools/host_dependence.py
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import _common  # tools/_common.py (the script's own folder is on sys.path)
import numpy as np

SETTINGS = {
    "default": {},
    "MKL_ENABLE_INSTRUCTIONS=SSE4_2": {"MKL_ENABLE_INSTRUCTIONS": "SSE4_2"},
    "MKL_ENABLE_INSTRUCTIONS=AVX2": {"MKL_ENABLE_INSTRUCTIONS": "AVX2"},
    "MKL_ENABLE_INSTRUCTIONS=AVX512": {"MKL_ENABLE_INSTRUCTIONS": "AVX512"},
    "MKL_CBWR=AVX2 (user setting)": {"MKL_CBWR": "AVX2"},
    "NUMBA_CPU_NAME=generic": {"NUMBA_CPU_NAME": "generic"},
    "NUMBA_CPU_NAME=haswell": {"NUMBA_CPU_NAME": "haswell"},
    "ATEN_CPU_CAPABILITY=avx2": {"ATEN_CPU_CAPABILITY": "avx2"},
    "ATEN_CPU_CAPABILITY=default": {"ATEN_CPU_CAPABILITY": "default"},
    "NumPy without AVX-512": {"NPY_DISABLE_CPU_FEATURES": "X86_V4,AVX512_ICL,AVX512_SPR"},
    "NumPy without AVX2/AVX-512": {"NPY_DISABLE_CPU_FEATURES": "X86_V3,X86_V4,AVX512_ICL,AVX512_SPR"},
    "OPENBLAS_CORETYPE=Haswell": {"OPENBLAS_CORETYPE": "Haswell"},
    "OPENBLAS_CORETYPE=Zen": {"OPENBLAS_CORETYPE": "Zen"},
}


def run(env_update: dict) -> tuple[dict, float]:
    code = "import json, hnnbook; from hnnbook import reproduction; print(json.dumps(reproduction.fingerprint()))"
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", code], env=dict(os.environ, **env_update),
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1]), time.perf_counter() - t0


def main() -> None:
    args = _common.parser(__doc__, _common.RESULTS).parse_args()
    from hnnbook import host

    rows, base = [], None
    for name, env in SETTINGS.items():
        if "OPENBLAS_CORETYPE" in env and os.environ.get("OPENBLAS_CORETYPE"):
            rows.append({"setting": name, "skipped": "OPENBLAS_CORETYPE is set on this machine"})
            continue
        fp, secs = run(env)
        base = base or fp
        digests = [k for k in fp if k not in ("histories", "platform")]
        rel = max(float(np.max(np.abs(np.array(fp["histories"][k]) - np.array(base["histories"][k]))
                                / np.abs(np.array(base["histories"][k])))) for k in base["histories"])
        promised, why = host.bit_promise(base["platform"], fp["platform"])
        rows.append({"setting": name, "seconds": round(secs, 1),
                     "differs": [k for k in digests if fp[k] != base[k]],
                     "max_rel_loss_difference": rel, "bit_promise": promised, "platform_differs": why})
    report = {"platform": base["platform"], "rows": rows, "date": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime())}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "host_dependence.json").write_text(json.dumps(report, indent=1) + "\n")
    print(f"{base['platform']['cpu']}, {base['platform']['openblas']}, NumPy {base['platform']['numpy_simd']}")
    print(f"{'setting':34s} {'differs from default':44s} {'loss rel.':>9s}  promise")
    for r in rows:
        if "skipped" in r:
            print(f"{r['setting']:34s} skipped: {r['skipped']}")
            continue
        print(f"{r['setting']:34s} {', '.join(r['differs']) or 'nothing':44s} {r['max_rel_loss_difference']:9.1e}  "
              f"{'bits' if r['bit_promise'] else 'round-off'}")


if __name__ == "__main__":
    main()
