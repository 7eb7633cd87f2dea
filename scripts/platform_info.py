"""What decides a run's floating-point results besides its code and config: ``OUT/platform.json``.

Every command is bit-for-bit deterministic on a given machine, but another CPU, another build of a
numeric library or another SIMD dispatch gives other last digits, and where a gate compares two
close numbers (the continual learner's J_anc test, paper Eq. 9) those digits can flip a decision
and every later one (README "Results on these machines"). So each run records, beside its
``config.yaml``, what its arithmetic ran on:

- the CPU (model name and its SIMD extensions) and the OS;
- the versions of Python and of each numeric library the command imported (numpy, torch, numba,
  OpenCV, PyBullet), torch's CPU kernel dispatch (``torch.backends.cpu.get_cpu_capability``) and
  thread count;
- the BLAS and OpenMP runtimes loaded in the process and the kernels they chose, from
  ``threadpoolctl.threadpool_info`` (a library made for this: OpenBLAS's core type, e.g. ``Haswell``
  or ``SkylakeX``, MKL's version and threading layer);
- the environment variables that change those choices (``ATEN_CPU_CAPABILITY``, ``MKL_CBWR``, ...).

Only libraries the command imported are described: recording them never imports one.
"""

from __future__ import annotations

import os
import platform
import sys
from pathlib import Path
from typing import Any

#: the platform record of a run folder
PLATFORM_FILE = "platform.json"
#: CPU extensions that change which SIMD kernels numpy, torch, OpenBLAS and MKL run
SIMD_FLAGS = ("sse4_2", "avx", "avx2", "fma", "avx512f", "avx512_vnni", "avx512_bf16", "amx_tile", "neon", "asimd")
#: environment variables that choose kernels or threads of the numeric libraries
FLOAT_ENV = (
    "ATEN_CPU_CAPABILITY",
    "MKL_CBWR",
    "MKL_ENABLE_INSTRUCTIONS",
    "ONEDNN_MAX_CPU_ISA",
    "OPENBLAS_CORETYPE",
    "NPY_DISABLE_CPU_FEATURES",
    "OMP_NUM_THREADS",
    "MKL_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "NUMBA_NUM_THREADS",
)


def _cpu() -> dict[str, Any]:
    model, flags = platform.processor() or None, set()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "model name" and value.strip():
                model = value.strip()
            elif key.strip() in ("flags", "Features"):
                flags.update(value.split())
    except OSError:  # not Linux: the model from platform alone
        pass
    return {
        "model": model,
        "machine": platform.machine(),
        "logical_cpus": os.cpu_count(),
        "simd": sorted(flags & set(SIMD_FLAGS)),
    }


def _libraries() -> dict[str, Any]:
    mods = sys.modules
    out: dict[str, Any] = {"python": platform.python_version()}
    if "numpy" in mods:
        out["numpy"] = mods["numpy"].__version__
    if "torch" in mods:
        torch = mods["torch"]
        out["torch"] = {
            "version": torch.__version__,
            "cpu_capability": torch.backends.cpu.get_cpu_capability(),
            "threads": torch.get_num_threads(),
            "mkl": torch.backends.mkl.is_available(),  # linked into torch, so threadpoolctl does not list it
            "mkldnn": torch.backends.mkldnn.is_available(),
        }
    for name, module in (("numba", "numba"), ("opencv", "cv2")):
        if module in mods:
            out[name] = getattr(mods[module], "__version__", None)
    if "pybullet" in mods:
        out["pybullet_api"] = mods["pybullet"].getAPIVersion()
    return out


def _runtimes() -> list[dict[str, Any]]:
    from threadpoolctl import threadpool_info

    keep = ("user_api", "internal_api", "version", "architecture", "threading_layer", "num_threads")
    runtimes = [
        {
            "library": Path(info["filepath"]).name if info.get("filepath") else None,
            **{k: info[k] for k in keep if k in info},
        }
        for info in threadpool_info()
    ]
    # threadpool_info lists the runtimes in the order the process loaded them, which varies from
    # run to run; sorted, two runs on one machine write the same record.
    return sorted(runtimes, key=lambda r: (str(r.get("user_api")), str(r["library"])))


def platform_record() -> dict[str, Any]:
    """The record :data:`PLATFORM_FILE` holds (see the module docstring)."""
    return {
        "cpu": _cpu(),
        "os": platform.platform(),
        "libraries": _libraries(),
        "blas_openmp": _runtimes(),
        "env": {k: os.environ[k] for k in FLOAT_ENV if k in os.environ},
    }


def write_platform_record(out: str | Path) -> Path:
    """Write ``OUT/platform.json`` (atomically)."""
    from scripts.io import write_json_atomic

    return write_json_atomic(Path(out) / PLATFORM_FILE, platform_record())
