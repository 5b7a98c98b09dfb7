"""A forked pool's workers inherit what every closed-loop run imports (FORK_PRELOAD): the command
line defers those modules to their first use, which in a campaign would be in each worker."""

import json
import subprocess
import sys

import pytest

from parksuite.experiments.executors import FORK_PRELOAD

SCRIPT = """
import json
import sys
from parksuite.experiments.executors import FORK_PRELOAD, LocalExecutor
before = [m for m in FORK_PRELOAD if m in sys.modules]
with LocalExecutor(1, {method!r}) as ex:
    ex.start()
    after = [m for m in FORK_PRELOAD if m in sys.modules]
print(json.dumps([before, after]))
"""


@pytest.mark.subprocess
@pytest.mark.parametrize("method", ["fork", "spawn"])
def test_a_forked_pool_loads_what_its_workers_run_first(method):
    r = subprocess.run([sys.executable, "-c", SCRIPT.format(method=method)], capture_output=True,
                       text=True, check=True)
    before, after = json.loads(r.stdout)
    assert before == []  # none loaded by the driver's own imports
    # a spawned worker imports its own anyway: the driver loads nothing for it
    assert after == (list(FORK_PRELOAD) if method == "fork" else [])
