# The README's Python example, examples/python/quickstart.py, run as a script: it must succeed and print the CLI's numbers.
import json
import re
import subprocess
import sys

import numpy as np

from conftest import ROBOTS, ROOT, assert_close

Q_INI_DEG = [-20.0, 0.0, -10.0, -140.0, 110.0, 155.0, 70.0]  # the quickstart's q_ini


def test_quickstart_prints_the_cli_numbers(cli_json):
    r = subprocess.run([sys.executable, str(ROOT / "examples" / "python" / "quickstart.py")],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    out = r.stdout
    m = re.search(r"^H_star at q_ini = (\[.*?\])$", out, re.M | re.S)
    assert m, out
    h_star = json.loads(m.group(1))
    doc = cli_json("inspect", "--robot", ROBOTS / "ffsm7.urdf", "--payload", ROBOTS / "ffsm7.payload.ron",
                   "--q=" + ",".join(repr(float(x)) for x in np.radians(Q_INI_DEG)))
    assert_close(h_star, doc["H_star"], "quickstart H_star")
    assert re.search(r"^CARE: relative residual [0-9.e+-]+, closed loop max Re [0-9.e+-]+$", out, re.M)
    plan = json.loads(re.search(r"^plan summary: (\{.*\})$", out, re.M).group(1))
    assert plan["constraints_satisfied"] is True
