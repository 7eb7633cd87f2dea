"""Each run records what its arithmetic ran on (scripts.platform_info): ``OUT/platform.json``."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from scripts.cli import main
from scripts.platform_info import PLATFORM_FILE, platform_record

ROOT = Path(__file__).resolve().parents[2]


def test_a_command_writes_the_record_beside_its_config(tmp_path):
    assert main(["world", "--scenario", "quick", "--out", str(tmp_path), "--view-size", "32", "24"]) == 0
    record = json.loads((tmp_path / PLATFORM_FILE).read_text())
    assert (tmp_path / "config.yaml").is_file()
    assert record["cpu"]["logical_cpus"] >= 1 and isinstance(record["cpu"]["simd"], list)
    assert record["libraries"]["numpy"] and "pybullet_api" in record["libraries"]  # the world command uses both
    assert all("user_api" in r for r in record["blas_openmp"])


def test_a_failed_command_writes_no_record(tmp_path):
    out = tmp_path / "out"
    assert main(["world", "--scenario", str(tmp_path / "missing.yaml"), "--out", str(out)]) == 2
    assert not (out / PLATFORM_FILE).exists()


def test_torch_and_the_kernel_variables_are_recorded_when_in_use(monkeypatch):
    import torch

    monkeypatch.setenv("ATEN_CPU_CAPABILITY", "default")
    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    record = platform_record()
    assert record["env"] == {"ATEN_CPU_CAPABILITY": "default", "OMP_NUM_THREADS": "1"}
    assert record["libraries"]["torch"]["version"] == torch.__version__
    assert record["libraries"]["torch"]["cpu_capability"] == torch.backends.cpu.get_cpu_capability()


def test_recording_imports_no_numeric_library():
    code = (
        "import sys; from scripts.platform_info import platform_record; r = platform_record(); "
        "print(sorted(m for m in ('numpy', 'torch', 'numba', 'cv2', 'pybullet') if m in sys.modules), sorted(r['libraries']))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT).stdout
    assert out.split() == ["[]", "['python']"]


def test_the_runtimes_are_recorded_in_one_order_whatever_order_they_loaded_in(monkeypatch):
    """threadpoolctl lists runtimes in load order, which varies between runs of one command."""
    import threadpoolctl

    from scripts.platform_info import _runtimes

    found = [
        {"filepath": "/x/libopenblas-a.so", "user_api": "blas", "internal_api": "openblas", "num_threads": 2},
        {"filepath": "/x/libgomp.so.1", "user_api": "openmp", "internal_api": "openmp", "num_threads": 1},
        {"filepath": "/x/libopenblas-b.so", "user_api": "blas", "internal_api": "openblas", "num_threads": 2},
    ]
    records = []
    for order in (found, found[::-1], found[1:] + found[:1]):
        monkeypatch.setattr(threadpoolctl, "threadpool_info", lambda order=order: list(order))
        records.append(_runtimes())
    assert records[0] == records[1] == records[2]
    assert [r["library"] for r in records[0]] == ["libopenblas-a.so", "libopenblas-b.so", "libgomp.so.1"]
