"""planning/ never imports pybullet, gymnasium, envs or torch."""

from __future__ import annotations

import subprocess
import sys


def test_planning_imports_stay_light():
    code = (
        "import sys\n"
        "import planning, planning.costmap, planning.primitives, planning.heuristics, planning.lattice\n"
        "import planning.sampling, planning.follower, planning.evaluate\n"
        "import numpy as np\n"
        "from planning.costmap import Costmap\n"
        "from planning.lattice import LatticePlanner\n"
        "from planning.primitives import generate_primitives\n"
        "from planning.sampling import SamplingPlanner, SamplingConfig\n"
        "cm = Costmap.from_tau(np.ones((30, 30)), (0, 0), 0.1)\n"
        "assert LatticePlanner(cm, generate_primitives(0.1, 0.5)).plan((0.8, 1.5, 0), (2.2, 1.5, 0)).found\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('pybullet', 'gymnasium', 'envs', 'torch'))\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "", f"planning pulled in {out.stdout.strip()}"
