"""The README's variable table is the FMU's interface, not a copy that drifts."""
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))

from readme_table import table  # noqa: E402


def test_readme_variable_table_matches_model_description():
    xml = subprocess.run(
        ["cargo", "xtask", "md"], cwd=ROOT, check=True, capture_output=True, text=True
    ).stdout
    want = table(xml)
    readme = (ROOT / "README.md").read_text()
    assert want in readme, (
        "README.md's variable table is out of date; regenerate it with\n"
        "  cargo xtask md > /tmp/md.xml && .venv/bin/python tools/readme_table.py /tmp/md.xml"
    )
