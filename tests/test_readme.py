"""The README is a front page whose commands are true: its quickstart runs as written, and CI runs its
test command."""
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_the_readme_is_a_front_page():
    assert len(README.splitlines()) <= 150
    assert not re.search(r"20\d\d-\d\d-\d\d", README), "no dated file names on the front page"


def test_the_first_python_block_runs_as_written_from_an_empty_folder(tmp_path):
    block = re.search(r"```python\n(.*?)```", README, re.S).group(1)
    r = subprocess.run([sys.executable, "-c", block], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "completed at t~ = 0.012" in r.stdout
    assert (tmp_path / "fig6.png").stat().st_size > 10_000


def test_ci_runs_the_readmes_commands():
    first = re.search(r"```bash\n(.*?)```", README, re.S).group(1)
    assert first.splitlines()[0].startswith("make demo") and first.splitlines()[1].startswith("make test")
    ci = (ROOT / ".ci" / "run").read_text()
    assert re.search(r"^make test$", ci, re.M) and re.search(r"^make docs$", ci, re.M)
