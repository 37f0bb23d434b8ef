"""The README's variable table is the FMU's interface, not a copy that drifts."""
import pathlib
import sys
import zipfile

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))

from readme_table import table  # noqa: E402


def test_readme_variable_table_matches_model_description(fmu_path):
    # the description the FMU ships (the bundle writes what `cargo xtask md`
    # prints); read from the archive rather than through a debug build of
    # the xtask, which took half a minute of CI
    with zipfile.ZipFile(fmu_path) as z:
        xml = z.read("modelDescription.xml").decode("utf-8")
    want = table(xml)
    readme = (ROOT / "README.md").read_text()
    assert want in readme, (
        "README.md's variable table is out of date; regenerate it with\n"
        "  cargo xtask md > /tmp/md.xml && .venv/bin/python tools/readme_table.py /tmp/md.xml"
    )
